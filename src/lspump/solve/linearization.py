"""Linearization at an operating point (Ch. 3.4, Eqs. 23-24, App. B).

A, B, C, D come from the exact derivatives of the implemented model (CasADi AD), in either
spool branch. The App. B Jacobian *as printed* is available for comparison only
(:func:`appendix_b_jacobian`, :func:`jacobian_comparison`, docs/reconciliations.md R6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .._check import choice
from ..errors import LspumpError, LspumpTypeError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, saved_fields
from .operating_point import OperatingPoint, free_indices, trim

__all__ = ["Linearization", "linearize", "appendix_b_jacobian", "jacobian_comparison"]


@dataclass(frozen=True)
class Linearization(Result):
    """Linear model ẋ = A x + B u, y = C x + D u about ``op`` (deviation variables)."""

    op: OperatingPoint
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]

    @property
    def state_scale(self) -> np.ndarray:
        """The state scale of :meth:`to_statespace` (``STATE_SCALE`` in state order; a
        system's own scales, drift states left out) [SI]."""
        S = model.state_scale(self.op.params)
        if len(S) != len(self.state_names):
            S = S[free_indices(self.op.params)]
        return S

    def to_statespace(self, scaled: bool = True):
        """A :class:`control.StateSpace` with named states, inputs and outputs.

        ``scaled=True`` (default): the state-scaled realisation ``z = x / state_scale``
        (states named ``x1_scaled``, ...; A' = T⁻¹AT, B' = T⁻¹B, C' = CT with T =
        diag(:attr:`state_scale`)). Inputs and outputs stay SI, so every input-output result
        (poles, zeros of a channel, ``dcgain``, ``frequency_response``, ``step_response``) is
        the SI model's; an initial state for ``initial_response`` is ``x0 / state_scale``.
        The SI matrices span ~1e-3 .. 1e13 and python-control's zeros and polynomial methods
        lose accuracy on them: ``scaled=False`` gives them (states named ``x1``, ...) as is.

        Parameters
        ----------
        scaled : bool
            The state-scaled realisation (default) or the SI matrices as they are.
        """
        import control

        if scaled:
            T = self.state_scale
            A, B, C = self.A * T[None, :] / T[:, None], self.B / T[:, None], self.C * T[None, :]
            states = [f"{n}_scaled" for n in self.state_names]
        else:
            A, B, C, states = self.A, self.B, self.C, list(self.state_names)
        return control.ss(
            A,
            B,
            C,
            self.D,
            states=states,
            inputs=list(self.input_names),
            outputs=list(self.output_names),
        )

    @property
    def eigenvalues(self) -> np.ndarray:
        return self.op.eigenvalues

    def to_dict(self) -> dict:
        """The ``lspump linearize --json`` contract."""
        return {
            "parameter_set": self.op.parameter_set,
            "states": list(self.state_names),
            "inputs": list(self.input_names),
            "outputs": list(self.output_names),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "C": self.C.tolist(),
            "D": self.D.tolist(),
            "branch": self.op.branch,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.op.eigenvalues],
            "stable": self.op.stable,
            **saved_fields(self),
        }

    def to_frame(self):
        """The state matrix A (rows: ∂f_i, columns: ∂x_j) as a DataFrame [SI]."""
        import pandas as pd

        if self.op.params.circuit is None:
            index = [f"f{n[1:]}" for n in self.state_names]
        else:
            index = [f"d{n}/dt" for n in self.state_names]
        return pd.DataFrame(self.A, index=index, columns=list(self.state_names))

    def summary(self) -> str:
        ev = ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in self.op.eigenvalues)
        return (
            f"linearization at the {self.op.branch} equilibrium "
            f"({'stable' if self.op.stable else 'unstable'}): {len(self.state_names)} states, "
            f"inputs {', '.join(self.input_names)}; eigenvalues [rad/s]: {ev}"
        )

    def plot(self):
        """Eigenvalue map of A."""
        return self.op.plot()


def linearize(
    p: Parameters | ParameterSet, op: OperatingPoint | None = None, *, jacobian: str = "exact"
) -> Linearization:
    """Linearize the model at ``op`` (default: :func:`~lspump.operating_point.trim`).

    Inputs: FCV area A_o [m²] and pump speed omega_p [rad/s]; in the test-bed mode also the
    load pressure p_load [Pa] (first); for a system of components every input its
    components use, in the system's order. Outputs: every state, the swash angle (Eq. 7)
    [rad] and the margin pressure x1 − x3 [Pa] (a system's: x1 less the pump's LS-port
    pressure, the output ``margin_pressure``). For a system, drift states
    (``StateSpec.drift``, a cylinder's stroke) are parameters: their rows and columns are
    removed (``state_names`` lists the others).

    ``jacobian="appendix-b"`` replaces A by the App. B formulas as printed (motor mode only).

    Parameters
    ----------
    p : Parameters or ParameterSet
        The parameter set.
    op : OperatingPoint, optional
        The equilibrium; default :func:`~lspump.solve.operating_point.trim` of ``p``.
    jacobian : {"exact", "appendix-b"}
        The exact Jacobian (CasADi AD) or the App. B partials as printed (motor mode only).
    """
    jacobian = choice(jacobian, "jacobian", ("exact", "appendix-b"))
    if op is not None and not isinstance(op, OperatingPoint):
        raise LspumpTypeError(
            f"linearize: op must be an OperatingPoint (lspump.trim(p)), got {type(op).__name__}"
        )
    op = op or trim(p)
    p = op.params
    if p.circuit is not None:
        if jacobian == "appendix-b":
            raise LspumpError(
                "the App. B Jacobian exists for the thesis's motor-load model only, not for a "
                "system of components"
            )
        return _linearize_system(op)
    names = model.state_names(p)
    n = len(names)
    A = model.jacobian(p, op.state, op.inputs)
    if jacobian == "appendix-b":
        A = appendix_b_jacobian(p, op)
    Bu = model.input_jacobian(p, op.state, op.inputs)  # columns: A_o, omega_p, p_load
    in_names: tuple[str, ...]
    if p.load_model == "motor":
        cols, in_names = [0, 1], ("A_o", "omega_p")
    else:
        cols, in_names = [2, 0, 1], ("p_load", "A_o", "omega_p")
    B = Bu[:, cols]
    x6 = op.as_dict()["x6"]
    C = np.vstack([np.eye(n), np.zeros((2, n))])
    D = np.zeros((n + 2, len(cols)))
    i6 = names.index("x6")
    C[n, i6] = -(1 / p.L) / (1 + ((p.y_max - x6) / p.L) ** 2)  # dα/dx6, Eq. 7
    C[n + 1, names.index("x1")] = 1.0
    if "x3" in names:
        C[n + 1, names.index("x3")] = -1.0
    else:
        D[n + 1, 0] = -1.0  # margin = x1 - p_load
    return Linearization(
        op, A, B, C, D, names, in_names, names + ("swash_angle", "margin_pressure")
    )


@lru_cache(maxsize=16)
def _output_functions(key):
    """CasADi ``(y, dy/dx, dy/du)`` of the outputs ``swash_angle`` and ``margin_pressure`` of
    the system ``key`` (exact, through the components' equations)."""
    import casadi as ca

    m = model.compiled(key)
    n_x, n_u, n_c = m.x.shape[0], m.u.shape[0], m.c.shape[0]
    out = model.equations(
        [m.x[i] for i in range(n_x)],
        [m.u[i] for i in range(n_u)],
        [m.c[i] for i in range(n_c)],
        model.casadi_ops(),
        key,
    )[1]
    y = ca.vertcat(out["swash_angle"], out["margin_pressure"])
    return ca.Function("lin_y", [m.x, m.u, m.c], [y, ca.jacobian(y, m.x), ca.jacobian(y, m.u)])


def _linearize_system(op: OperatingPoint) -> Linearization:
    """The linearization of a system of components at ``op``: inputs every input the
    components use (:attr:`~lspump.model.system.System.used_inputs`, system order),
    outputs every (non-drift) state, the swash angle and the margin pressure (x1 less the
    pump's LS-port pressure), their rows from the exact derivatives of the outputs. Drift
    states (:attr:`OperatingPoint.fixed`) are parameters: their rows and columns are removed
    from A, their columns from C."""
    p = op.params
    sysm = p.system
    free = free_indices(p)
    names = tuple(sysm.state_names[i] for i in free)
    n = len(names)
    A = model.jacobian(p, op.state, op.inputs)[np.ix_(free, free)]
    Bu = model.input_jacobian(p, op.state, op.inputs)[free, :]
    in_names = tuple(sysm.used_inputs)
    cols = [sysm.input_names.index(k) for k in in_names]
    B = Bu[:, cols]
    _, dydx, dydu = _output_functions(p.model_key)(op.state, op.inputs, model.constants(p))
    C = np.vstack([np.eye(n), np.asarray(dydx)[:, free]])
    D = np.vstack([np.zeros((n, len(cols))), np.asarray(dydu)[:, cols]])
    return Linearization(
        op, A, B, C, D, names, in_names, names + ("swash_angle", "margin_pressure")
    )


def appendix_b_jacobian(p: Parameters, op: OperatingPoint) -> np.ndarray:
    """The App. B partial derivatives exactly as printed (x_{4o} where the opening belongs,
    K_SVA added by hand to ∂f5/∂x1 and ∂f5/∂x2, Ch. 4.2). For comparison only (R6).

    Parameters
    ----------
    p : Parameters
        A motor-mode set.
    op : OperatingPoint
        The equilibrium the partials are evaluated at.
    """
    p, _ = as_params(p, "appendix_b_jacobian: p")
    if p.load_model != "motor":
        raise LspumpError("the App. B Jacobian exists for the motor-load model only")
    x1, x2, x3, x4, _, x6, _, _ = op.state
    A_o, w = op.inputs[0], op.inputs[1]
    b, rho, Cd = p.beta, p.rho, p.C_d
    m12 = p.m_1 + p.m_2
    J = np.zeros((8, 8))
    r13 = math.sqrt((x1 - x3) / rho)
    r12 = math.sqrt((x1 - x2) / rho)
    r2 = math.sqrt(x2 / rho)
    geo = (x6 - p.y_max) ** 2 / p.L**2 + 1
    J[0, 0] = -math.sqrt(2) * A_o * b * Cd / (2 * p.V_pd * rho * r13)
    J[0, 2] = -J[0, 0]
    J[0, 5] = -b * p.V_d * w / (p.L * p.V_pd * p.alpha_max * geo)
    J[0, 6] = -p.A_bias * b / p.V_pd
    pdx = math.pi * p.d * x4
    J[1, 0] = math.sqrt(2) * pdx * b * Cd / (2 * p.V_c * rho * r12)
    J[1, 1] = -math.sqrt(2) * b * Cd / (2 * p.V_c * rho) * (pdx / r12 + p.K_SVA / r2)
    J[1, 3] = math.sqrt(2) * b * Cd * math.pi * p.d * r12 / p.V_c
    J[1, 6] = -p.A_control * b / p.V_c
    J[2, 0] = math.sqrt(2) * A_o * b * Cd / (2 * p.V_L * rho * r13)
    J[2, 2] = -J[2, 0]
    J[2, 7] = -p.V_m * b / p.V_L
    J[3, 4] = 1.0
    ff = 2 * Cd**2 * math.cos(p.theta) * (2 * p.K_SVA + pdx) / (p.C_c * p.m_spool)
    J[4, 0] = p.A_A / p.m_spool - ff
    J[4, 1] = -ff
    J[4, 2] = -p.A_A / p.m_spool
    J[4, 3] = (
        -2 * math.pi * p.d * Cd**2 * math.cos(p.theta) * (x1 - x2) / (p.C_c * p.m_spool)
        - p.k_spool / p.m_spool
    )
    J[4, 4] = -p.K_SV / p.m_spool
    J[5, 6] = 1.0
    J[6, 0] = -p.A_bias / m12 + p.C_p / (m12 * p.L)
    J[6, 1] = p.A_control / m12
    J[6, 5] = -p.k_1 / m12 + p.C_i / (m12 * p.L**2 * geo)
    J[6, 6] = -p.K_AG / m12
    J[7, 2] = p.V_m / p.J_m
    J[7, 7] = -p.b_m / p.J_m
    return J


_REASONS = {
    (1, 0): "App. B uses x4o where the metering opening x4o - x_null belongs (R6)",
    (1, 1): "App. B uses x4o where the opening belongs; exact adds nothing else",
    (4, 0): "App. B adds K_SVA by hand (Ch. 4.2) and uses x4o for the opening",
    (4, 1): "App. B adds K_SVA by hand, uses x4o, and has the opposite sign of the "
    "flow-force x2 term (exact: +K_ff·opening/m)",
}


def jacobian_comparison(p: Parameters, op: OperatingPoint | None = None):
    """Side-by-side table of every nonzero partial: printed (App. B), exact, relative
    difference and the reason for each difference. Returns a pandas DataFrame.

    Parameters
    ----------
    p : Parameters
        A motor-mode set.
    op : OperatingPoint, optional
        The equilibrium; default :func:`~lspump.solve.operating_point.trim` of ``p``.
    """
    import pandas as pd

    p, _ = as_params(p, "jacobian_comparison: p")
    op = op or trim(p)
    Je = model.jacobian(p, op.state, op.inputs)
    Jb = appendix_b_jacobian(p, op)
    rows = []
    for i in range(8):
        for j in range(8):
            e, b = Je[i, j], Jb[i, j]
            if e == 0 and b == 0:
                continue
            rel = abs(b - e) / max(abs(e), abs(b))
            if (i, j) in _REASONS:
                reason = _REASONS[(i, j)]
            elif rel < 1e-4:
                reason = "agree (differences: sqrt regularisation, rounding)"
            elif b == 0:
                reason = "not in App. B (e.g. leakage or flow-force term of the exact model)"
            else:
                reason = "differs"
            rows.append(
                {
                    "entry": f"df{i + 1}/dx{j + 1}",
                    "appendix_b": b,
                    "exact": e,
                    "rel_diff": rel,
                    "reason": reason,
                }
            )
    return pd.DataFrame(rows)
