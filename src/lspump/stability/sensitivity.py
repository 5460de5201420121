"""Exact local sensitivities of every eigenvalue to every parameter (thesis Ch. 8, item 4:
"identify additional parameters that may cause instability").

At an operating point x*(p) with f(x*, p) = 0 (:func:`~lspump.solve.operating_point.trim`) the
state matrix is A(p) = ∂f/∂x (x*(p), p). A parameter moves both the equations and the
operating point; by the implicit-function theorem

    dx*/dp = −(∂f/∂x)⁻¹ ∂f/∂p,       dA/dp = ∂²f/∂x² · dx*/dp + ∂²f/∂x∂p,

and for a simple eigenvalue λ with right and left eigenvectors v, w (Aᴴw = λ̄w)

    dλ/dp = wᴴ (dA/dp) v / (wᴴ v).

Every derivative of f is CasADi's algorithmic differentiation of the model (Eqs. 4-22,
:func:`~lspump.model.equations.equations`) with the parameters as symbols: the derived
constants (areas, x_null, the flow-force gain K_ff, the stop dampings, ...) are written here
as symbolic functions of the parameters and checked at every call against
:func:`~lspump.model.equations.constants`. The eigenvector formula is evaluated on the
state-scaled matrix (similar to A, so the same eigenvalues; well-conditioned eigenvectors).

Reported per parameter: ``d_max_real_d_log_p`` = p ∂Re λ_c/∂p [rad/s per unit relative change]
for the critical mode λ_c (largest real part; of a pair, Im >= 0),
``d_frequency_hz_d_log_p`` = p ∂Im λ_c/∂p / 2π [Hz], ``d_damping_d_log_p`` (ζ = −Re λ/|λ|)
and the same per SI unit (``d_max_real_d_p``: the only useful number for a parameter whose
value is 0, such as ``P_tank``). ``check=True`` adds central finite differences of re-trimmed
designs (the test of the exact values). The number of pistons ``N`` is differentiated as a
real number (its finite difference is skipped: N is a whole number).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Sequence

import numpy as np

from .._check import choice, real
from ..errors import LspumpError, LspumpTypeError, NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, saved_fields
from ..solve.keys import key_info
from ..solve.operating_point import OperatingPoint, trim

__all__ = [
    "EigenSensitivity",
    "eigen_sensitivity",
    "PARAMETER_KEYS",
    "symbolic_constants",
    "all_keys",
]

#: every numeric parameter, in :class:`Parameters` field order
PARAMETER_KEYS = tuple(
    f.name for f in dataclasses.fields(Parameters) if f.metadata["check"] == "number"
)


def symbolic_constants(P: dict):
    """The constants of :func:`~lspump.model.equations.constants` as functions of the
    parameters ``P`` (``{key: symbol}``), in :data:`CONSTANT_NAMES` order.

    Parameters
    ----------
    P : dict
        ``{key: CasADi symbol}`` of the parameters.
    """
    import casadi as ca

    pi = math.pi
    m_act = P["m_1"] + P["m_2"]
    A_A = pi * P["d"] ** 2 / 4
    x_null = P["margin"] * A_A / P["k_spool"] - P["x_p"]
    d = {
        "beta": P["beta"],
        "V_pd": P["V_pd"],
        "V_c": P["V_c"],
        "V_L": P["V_L"],
        "V_d": P["V_d"],
        "alpha_max": P["alpha_max"],
        "C_d": P["C_d"],
        "s2r": ca.sqrt(2.0 / P["rho"]),
        "A_bias": P["area_factor_bias"] * pi * P["d_bias"] ** 2 / 4,
        "A_control": P["area_factor_control"] * pi * P["d_control"] ** 2 / 4,
        "A_A": A_A,
        "pid": pi * P["d"],
        "K_SVA": P["K_SVA"],
        "P_tank": P["P_tank"],
        "dp_lam": P["dp_laminar"],
        "K_ff": 2 * P["C_d"] ** 2 * pi * P["d"] * ca.cos(P["theta"]) / P["C_c"],
        "x_p": P["x_p"],
        "x_null": x_null,
        "k_spool": P["k_spool"],
        "K_SV": P["K_SV"],
        "m_spool": P["m_spool"],
        "y_p": P["y_p"],
        "k_1": P["k_1"],
        "K_AG": P["K_AG"],
        "m_act": m_act,
        "L": P["L"],
        "y_max": P["y_max"],
        "Ci_per_w2": P["N"] * P["M_p"] * P["r"] ** 2 / 2,
        "C_p": P["N"] * P["A_p"] * P["r"] * P["gamma"] / (2 * pi),
        "V_m": P["V_m"],
        "b_m": P["b_m"],
        "J_m": P["J_m"],
        "x4_min": x_null - P["spool_travel"],
        "x4_max": x_null + P["spool_travel"],
        "k_ss": P["k_stop_spool"],
        "c_ss": 2 * P["zeta_stop"] * ca.sqrt(P["k_stop_spool"] * P["m_spool"]),
        "k_sa": P["k_stop_actuator"],
        "c_sa": 2 * P["zeta_stop"] * ca.sqrt(P["k_stop_actuator"] * m_act),
        "band": P["p_floor_band"],
        "droop": P["ls_droop"],
        "droop_knee": P["ls_droop_knee"],
        "droop_width": P["ls_droop_width"],
    }
    d.update(model.extension_constants(P, model.casadi_ops()))
    missing = [k for k in model.CONSTANT_NAMES if k not in d]
    if missing:  # pragma: no cover - guards a change of the model's constants
        raise RuntimeError(
            f"lspump.stability.sensitivity does not know the model constants "
            f"{missing}: update symbolic_constants"
        )
    return ca.vertcat(*[d[k] for k in model.CONSTANT_NAMES])


def all_keys(load_model) -> tuple[str, ...]:
    """The parameters a design's eigenvalues are differentiated by: :data:`PARAMETER_KEYS`,
    then (a system of components) each component parameter ``COMPONENT.KEY`` in the system's
    constant order."""
    sysm = model.system_of(load_model)
    return PARAMETER_KEYS + tuple(sysm.component_constants)


def _values(p: Parameters, keys) -> np.ndarray:
    vals = p.circuit.values() if p.circuit is not None else {}
    return np.array([vals[k] if "." in k else getattr(p, k) for k in keys], dtype=float)


@lru_cache(maxsize=8)
def _functions(load_model):
    """CasADi functions of (x, p): f, ∂f/∂x, ∂f/∂p, ∂vec(∂f/∂x)/∂x, ∂vec(∂f/∂x)/∂p, and c(p);
    ``p`` holds :func:`all_keys` (a system's component parameters are its constants as they
    are; a component input defaults to the parameter its ``default_key`` names, else 0)."""
    import casadi as ca

    m = model.compiled(load_model)
    sysm = model.system_of(load_model)
    keys = all_keys(load_model)
    th = ca.SX.sym("p", len(keys))
    P = {k: th[i] for i, k in enumerate(keys)}
    c = symbolic_constants(P)
    u = ca.vertcat(P["A_o"], P["omega_p"], 0.0)  # default_inputs: the set's own inputs
    if not sysm.is_thesis:
        c = ca.vertcat(c, *[P[k] for k in sysm.component_constants])
        extra = []
        for name in sysm.input_names[3:]:
            comp, spec = sysm.input_specs[name]
            extra.append(P[f"{comp.name}.{spec.default_key}"] if spec.default_key else 0.0)
        if extra:
            u = ca.vertcat(u, *extra)
    x = ca.SX.sym("x", m.n_x)
    f = m.f(x, u, c)
    Jx = ca.jacobian(f, x)
    Jp = ca.jacobian(f, th)
    vJ = ca.vec(Jx)  # column-major
    F = ca.Function(
        "lspump_sensitivity", [x, th], [f, Jx, Jp, ca.jacobian(vJ, x), ca.jacobian(vJ, th)]
    )
    C = ca.Function("lspump_constants", [th], [c])
    return F, C


@dataclass
class EigenSensitivity(Result):
    """Derivatives of every eigenvalue of the exact Jacobian at an operating point with respect
    to every parameter (the operating point moving with the parameter).

    Attributes
    ----------
    op : OperatingPoint
    keys : tuple of str
        Parameters, in :data:`PARAMETER_KEYS` order (or the ones asked for).
    values : ndarray
        Their values [SI].
    d_eig : ndarray, complex, (n_eigenvalues, n_keys)
        dλ_i/dp_k [rad/s per SI unit of p_k]; rows ordered as ``op.eigenvalues``.
    d_state : ndarray, (n_states, n_keys)
        dx*/dp_k, the motion of the operating point [SI per SI].
    critical : int
        Row of the critical mode (largest real part; of a pair, Im >= 0).
    fd : ndarray, complex, (n_keys,) or None
        Central finite differences of the critical eigenvalue (``check=True``), NaN where
        skipped (whole-number parameters).
    """

    op: OperatingPoint
    keys: tuple[str, ...]
    values: np.ndarray
    d_eig: np.ndarray
    d_state: np.ndarray
    critical: int
    fd: np.ndarray | None = None
    parameter_set: str = ""
    _rows: list | None = field(default=None, repr=False)

    @property
    def eigenvalues(self) -> np.ndarray:
        return self.op.eigenvalues

    @property
    def critical_eigenvalue(self) -> complex:
        return complex(self.op.eigenvalues[self.critical])

    def ranking(self) -> list[dict]:
        """One row per parameter for the critical mode, most influential first (by
        ``|d_max_real_d_log_p|``; parameters whose value is 0 follow, by ``|d_max_real_d_p|``)."""
        if self._rows is not None:
            return self._rows
        lam = self.critical_eigenvalue
        d = self.d_eig[self.critical]
        mag = abs(lam)
        rows = []
        for j, k in enumerate(self.keys):
            v = float(self.values[j])
            dre, dim = float(d[j].real), float(d[j].imag)
            dzeta = (
                (-dre / mag + lam.real * (lam.real * dre + lam.imag * dim) / mag**3)
                if mag > 0
                else 0.0
            )
            info = key_info(self.op.params, k).metadata
            row = {
                "key": k,
                "value": v,
                "unit": info["unit"],
                "symbol": info["symbol"],
                "description": info["description"],
                "d_max_real_d_log_p": v * dre,
                "d_frequency_hz_d_log_p": v * dim / (2 * math.pi),
                "d_imag_d_log_p": v * dim,
                "d_damping_d_log_p": v * dzeta,
                "d_max_real_d_p": dre,
                "d_frequency_hz_d_p": dim / (2 * math.pi),
            }
            if self.fd is not None:
                fdv = self.fd[j]
                row["fd_d_max_real_d_log_p"] = v * fdv.real if np.isfinite(fdv) else None
                row["fd_d_frequency_hz_d_log_p"] = (
                    v * fdv.imag / (2 * math.pi) if np.isfinite(fdv) else None
                )
            rows.append(row)
        rows.sort(
            key=lambda r: (
                r["value"] == 0,
                -abs(r["d_max_real_d_log_p"]) if r["value"] != 0 else -abs(r["d_max_real_d_p"]),
            )
        )
        self._rows = rows
        return rows

    def matrix(self, kind: str = "real"):
        """``d Re λ_i / d ln p_k`` (``kind="real"``) or ``d Im λ_i / d ln p_k`` (``"imag"``) for
        every eigenvalue (rows) and parameter (columns) as a DataFrame [rad/s].

        Parameters
        ----------
        kind : {"real", "imag"}
            The part of the eigenvalues differentiated.
        """
        import pandas as pd

        kind = choice(kind, "kind", ("real", "imag"))
        D = self.d_eig * self.values[None, :]
        M = D.real if kind == "real" else D.imag
        idx = [f"{e.real:.4g}{e.imag:+.4g}j" for e in self.op.eigenvalues]
        return pd.DataFrame(M, index=idx, columns=list(self.keys))

    def to_dict(self) -> dict:
        """The ``lspump sensitivity --json`` contract."""
        lam = self.critical_eigenvalue
        return {
            "parameter_set": self.parameter_set,
            "branch": self.op.branch,
            "stable": bool(self.op.stable),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.op.eigenvalues],
            "critical_mode": {
                "re": lam.real,
                "im": lam.imag,
                "frequency_hz": abs(lam.imag) / (2 * math.pi),
                "damping": -lam.real / abs(lam) if abs(lam) else None,
            },
            "ranking": self.ranking(),
            **saved_fields(self),
        }

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.ranking())

    def summary(self) -> str:
        lam = self.critical_eigenvalue
        lines = [
            f"critical mode {lam.real:.4g} {'+' if lam.imag >= 0 else '-'} "
            f"{abs(lam.imag):.4g}j rad/s ({abs(lam.imag) / (2 * math.pi):.3f} Hz) at the "
            f"{self.op.branch} equilibrium of {self.parameter_set or 'the design'}; "
            "change per unit relative change of each parameter (x 0.01 for 1 %):"
        ]
        for r in self.ranking()[:15]:
            lines.append(
                f"  {r['key']:22s} d(max Re)/dln p {r['d_max_real_d_log_p']: .4g} rad/s, "
                f"d f/dln p {r['d_frequency_hz_d_log_p']: .4g} Hz"
            )
        return "\n".join(lines)

    def plot(self, top: int = 15):
        """The ranking of the parameters by their effect on the critical eigenvalue, as a Figure.

        Parameters
        ----------
        top : int
            Parameters shown (the largest sensitivities), >= 1.
        """
        from ..plotting.campaign import plot_sensitivity_ranking

        return plot_sensitivity_ranking(
            self.ranking(),
            top,
            title=(
                f"{self.parameter_set or 'design'}: critical mode "
                f"{abs(self.critical_eigenvalue.imag) / (2 * math.pi):.2f} Hz"
            ),
        )


def _critical_index(ev: np.ndarray) -> int:
    top = np.nonzero(ev.real == ev.real.max())[0]  # a pair shares its real part exactly
    return int(top[np.argmax(ev.imag[top])])


def eigen_sensitivity(
    p: Parameters | ParameterSet,
    *,
    op: OperatingPoint | None = None,
    keys: Sequence[str] | None = None,
    check: bool = False,
    rel_step: float = 1e-5,
) -> EigenSensitivity:
    """Exact eigenvalue sensitivities of design ``p`` at its operating point ``op`` (default
    :func:`trim`) to the parameters ``keys`` (default all, :data:`PARAMETER_KEYS`).

    ``check=True`` also differentiates the critical eigenvalue by central finite differences
    (relative step ``rel_step``; the designs re-trimmed from ``op``), stored in ``.fd`` and in
    the ranking's ``fd_*`` columns.

    Parameters
    ----------
    p : Parameters or ParameterSet
        The design.
    op : OperatingPoint, optional
        Its equilibrium; default :func:`~lspump.solve.operating_point.trim` of ``p``.
    keys : sequence of str, optional
        Parameter keys to differentiate by (:class:`~lspump.model.parameters.Parameters`
        fields, or a system's component parameters ``COMPONENT.KEY``); default all of
        :func:`all_keys` (:data:`PARAMETER_KEYS`, then a system's component parameters).
    check : bool
        Also differentiate the critical eigenvalue by central finite differences.
    rel_step : float
        Relative step of those finite differences [-], in (0, 0.1].
    """
    p, set_name = as_params(p, "eigen_sensitivity: p")
    if op is None:
        op = trim(p)
    elif not isinstance(op, OperatingPoint):
        raise LspumpTypeError(
            f"eigen_sensitivity: op must be an OperatingPoint, got {type(op).__name__}"
        )
    every = all_keys(p.model_key)
    if keys is None:
        keys = every
    else:
        if isinstance(keys, str) or not all(isinstance(k, str) for k in keys) or not keys:
            raise LspumpError("eigen_sensitivity: keys must be a non-empty list of parameter names")
        for k in keys:
            if key_info(p, k).check != "number":
                raise LspumpError(f"eigen_sensitivity: {k} is not a numeric parameter")
    if op.fixed:
        raise LspumpError(
            "eigen_sensitivity: the system has drift states ("
            + ", ".join(op.fixed)
            + "); sensitivities with drift states held are not implemented"
        )
    rel_step = real(rel_step, "rel_step", lo=1e-9, hi=1e-2)
    from .._check import boolean

    check = boolean(check, "check")  # 'yes' was taken as True
    F, Cf = _functions(p.model_key)
    theta = _values(p, every)
    c_sym = np.asarray(Cf(theta)).ravel()
    c_num = model.constants(p)
    if not np.allclose(c_sym, c_num, rtol=1e-12, atol=0):  # pragma: no cover - model changed
        bad = [
            n
            for n, a, b in zip(p.system.constant_names, c_sym, c_num)
            if not math.isclose(a, b, rel_tol=1e-12)
        ]
        raise RuntimeError(
            f"symbolic_constants differ from model.constants in {bad}: update "
            "lspump.stability.sensitivity"
        )
    _f, J, Jp, Hx, Hp = (np.asarray(v) for v in F(op.state, theta))
    n = J.shape[0]
    try:
        dx = -np.linalg.solve(J, Jp)
    except np.linalg.LinAlgError:
        raise LspumpError(
            "eigen_sensitivity: the Jacobian is singular at the operating point "
            "(a fold): the operating point does not move smoothly"
        ) from None
    dvecA = Hx @ dx + Hp  # (n*n, n_p), column-major vec
    T = model.state_scale(p)
    from scipy.linalg import eig

    As = J * T[None, :] / T[:, None]
    lam, vl, vr = eig(As, left=True, right=True)
    col = [every.index(k) for k in keys]
    dA = dvecA[:, col].reshape(n, n, len(col), order="F")  # dA[i, j, k]
    dAs = dA * (T[None, :] / T[:, None])[:, :, None]
    L = vl.conj().T
    denom = np.einsum("ij,ji->i", L, vr)
    dlam = np.einsum("ij,jlk,li->ik", L, dAs, vr) / denom[:, None]
    order = [int(np.argmin(np.abs(lam - e))) for e in op.eigenvalues]
    d_eig = dlam[order]
    crit = _critical_index(op.eigenvalues)
    fd = None
    if check:
        fd = np.array([_finite_difference(p, op, k, crit, rel_step) for k in keys])
    return EigenSensitivity(op, tuple(keys), theta[col], d_eig, dx[:, col], crit, fd, set_name)


def _finite_difference(
    p: Parameters, op: OperatingPoint, key: str, crit: int, rel_step: float
) -> complex:
    info = key_info(p, key)
    md = info.metadata
    if _is_integer(p, key):
        return complex(np.nan, np.nan)
    v = float(_values(p, [key])[0])
    h = rel_step * (abs(v) if v != 0 else max(abs(md["typical"].lo), abs(md["typical"].hi), 1.0))
    lam0 = op.eigenvalues[crit]

    def at(val):
        try:
            q = p.replace(**{key: val})
            o = trim(q, x0=op.state)
        except (NoEquilibriumError, SolverError, LspumpError):
            return None
        if o.branch != op.branch:
            return None
        return o.eigenvalues[np.argmin(np.abs(o.eigenvalues - lam0))]

    hi, lo = at(v + h), at(v - h)
    if hi is not None and lo is not None:
        return complex((hi - lo) / (2 * h))
    if hi is not None:
        return complex((hi - lam0) / h)
    if lo is not None:
        return complex((lam0 - lo) / h)
    return complex(np.nan, np.nan)


def _is_integer(p: Parameters, key: str) -> bool:
    if "." not in key:
        import dataclasses as _dc

        return bool({f.name: f for f in _dc.fields(Parameters)}[key].metadata.get("integer"))
    from ..model.components.base import COMPONENT_TYPES

    comp, _, k = key.partition(".")
    spec = p.circuit.component(comp)
    return any(ps.key == k and ps.integer for ps in COMPONENT_TYPES[spec.type].parameters)
