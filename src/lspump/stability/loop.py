"""Loop breaking: the SISO linear element G(s) seen by a saturated quantity (Ch. 5.2, Eq. 32).

The thesis moves the Jacobian entries that route the saturated state (x6 for the actuator
case, x4 for the PDFCV case) into an input matrix B, zeroes them in A, and takes that state
as the output (C = e_k): G(s) = C (sI − A')⁻¹ B (Eq. 32). Which entries are moved decides
G(s). Reconciliation R7: Eq. 31's denominator keeps the actuator dynamics and Eq. 30's keeps the
spool stiffness pair, so only the path *through the saturated quantity* was moved:

* actuator case: ∂f1/∂x6 (swash angle → pump flow, Eq. 5);
* spool case: ∂f2/∂x4 (metering area → control flow, Eq. 9).

``routing="column"`` moves the whole column instead (the thesis's text description).

Sign convention: the loop is *positive* feedback (Ch. 5.2): closing u = y gives A' + B C = A,
so 1 − G(s) = 0 at the eigenvalues of A, and a limit cycle solves G(jω) N(A) = 1. The
thesis's plots show −G(jω) against −1/N(A), the textbook negative-feedback picture.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._check import array, choice, did_you_mean
from ..errors import LspumpError, LspumpTypeError
from ..results import Result, saved_fields
from ..solve.operating_point import OperatingPoint

__all__ = ["CASES", "LoopTransfer", "loop_transfer", "frequency_grid"]

#: ``{case: (saturated state, default routed rows)}``: the pump's states, present in every
#: system (R7: the actuator case routes ∂f1/∂x6, the spool case ∂f2/∂x4); the loop-break
#: points are declared by the components (``System.loop_breaks``), these are the pump's.
CASES = {
    "actuator": ("x6", ["x1"]),
    "spool": ("x4", ["x2"]),
}


@dataclass(frozen=True)
class LoopTransfer(Result):
    """G(s) of one saturation case: state space (A', B, C, 0) and its zpk form.

    ``A``, ``B``, ``C`` are in SI units (entries span 1e-3 .. 1e13). The python-control objects
    are the same G(s) in forms that python-control's own functions handle to full accuracy
    (tested for every scenario and case, tests/stability/test_python_control.py; table in
    docs/python_control.md):

    * :attr:`ss`: the state-scaled realisation (states ``x / STATE_SCALE``, named
      ``x1_scaled``..; input and output in SI) for ``poles``, ``zeros``, ``dcgain``,
      ``frequency_response``, ``bode_plot``, ``nyquist_response``, ``feedback``,
      ``step_response``, ``stability_margins``, ...;
    * :attr:`tf`: the zpk form with exactly conjugate pole and zero pairs (real
      polynomials).

    Sign: G is the *positive*-feedback loop (module docstring): ``control.feedback(G.ss, 1,
    sign=+1)`` has the Jacobian's eigenvalues as poles, and python-control's negative-feedback
    criteria (``nyquist_response``, ``stability_margins``) apply to ``-G``."""

    case: str
    state: str
    routed: tuple[str, ...]  # rows whose entry in the state's column went into B
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    op: OperatingPoint

    @property
    def ss(self):
        """A :class:`control.StateSpace` of G on the state-scaled realisation: states
        ``z = x / STATE_SCALE`` (named ``x1_scaled``, ...), input ``u`` (the routed
        ``state``, SI) and output the saturated state (SI); the same G(s) as ``(A, B, C)``."""
        import control

        T = self._scale
        names = (
            self.op.free_names
            if self.op is not None
            else tuple(f"x{i + 1}" for i in range(self.A.shape[0]))
        )
        return control.ss(
            self.A * T[None, :] / T[:, None],
            self.B / T[:, None],
            self.C * T[None, :],
            np.zeros((1, 1)),
            states=[f"{n}_scaled" for n in names],
            inputs=[f"{self.state}_in"],
            outputs=[self.state],
        )

    @property
    def poles(self) -> np.ndarray:
        return _sort(np.linalg.eigvals(self.A))

    @property
    def zeros(self) -> np.ndarray:
        """Transmission zeros: finite generalized eigenvalues of the Rosenbrock pencil, with the
        states scaled to O(1) first (the raw matrices span 1e-3..1e13 and lose the zeros)."""
        from scipy.linalg import eigvals

        T = self._scale
        A = self.A * T[None, :] / T[:, None]
        B = self.B / T[:, None]
        C = self.C * T[None, :]
        n = A.shape[0]
        M = np.block([[A, B], [C, np.zeros((1, 1))]])
        E = np.block([[np.eye(n), np.zeros((n, 1))], [np.zeros((1, n + 1))]])
        z = eigvals(M, E)
        z = z[np.isfinite(z) & (np.abs(z) < 1e12)]
        return _sort(z)

    @property
    def gain(self) -> float:
        """zpk gain k: G(s) = k Π(s − z) / Π(s − p), from G evaluated at a regular point."""
        s0 = 1j * 1e3 + 1.0
        num = np.prod(s0 - self.zeros)
        den = np.prod(s0 - self.poles)
        return float((self.freqresp(np.array([s0]), s=True)[0] * den / num).real)

    @property
    def tf(self):
        """A :class:`control.TransferFunction` k Π(s − z) / Π(s − p) of the zpk form, with the
        numerical roots made exactly conjugate-symmetric first (complex pairs averaged, real
        roots' round-off imaginary parts dropped) so that the polynomials are real (SciPy's
        ``zpk2tf`` returns complex coefficients otherwise, which python-control rejects)."""
        import control

        return control.zpk(
            _conjugate_symmetric(self.zeros),
            _conjugate_symmetric(self.poles),
            self.gain,
            inputs=[f"{self.state}_in"],
            outputs=[self.state],
        )

    def freqresp(self, w: np.ndarray, s: bool = False) -> np.ndarray:
        """G(jω) for an array of ω [rad/s] (or G(s) for complex s with ``s=True``), evaluated
        by a modal decomposition of A' (fast for 10⁵ frequencies), or by direct solves when
        A' is (nearly) defective.

        Parameters
        ----------
        w : ndarray
            Angular frequencies [rad/s] (or complex values of s [rad/s] with ``s=True``).
        s : bool
            Treat ``w`` as values of the Laplace variable s instead of ω.
        """
        sv = np.asarray(w, dtype=complex) if s else 1j * np.asarray(w, dtype=float)
        modal = self._modal
        if modal is not None:
            lam, r = modal
            return (r[None, :] / (sv[:, None] - lam[None, :])).sum(axis=1)
        # (nearly) defective A: modal sums lose accuracy; solve (sI - A) x = B per frequency
        n = self.A.shape[0]
        M = sv[:, None, None] * np.eye(n)[None] - self.A[None]
        x = np.linalg.solve(
            M, np.broadcast_to(self.B[:, 0].astype(complex), (sv.size, n))[..., None]
        )
        return x[..., 0] @ self.C[0]

    @cached_property
    def _modal(self):
        """Poles and residues of G (None when A' is too close to defective for them), from the
        state-scaled realisation (the raw one's eigenvectors are ill-conditioned by units)."""
        T = self._scale
        A = self.A * T[None, :] / T[:, None]
        lam, V = np.linalg.eig(A)
        if np.linalg.cond(V) >= 1e8:
            return None
        return lam, ((self.C[0] * T) @ V) * np.linalg.solve(V, self.B[:, 0] / T)

    @property
    def _scale(self) -> np.ndarray:
        if self.op is None:
            return np.ones(self.A.shape[0])
        return self.op.free_scale()

    @property
    def open_loop_rhp_poles(self) -> int:
        return int(np.sum(self.poles.real > 0))

    def closed_loop_poles(self, gain: float = 1.0) -> np.ndarray:
        """Poles of the positive loop u = gain·y: eigenvalues of A' + gain·B C.

        Parameters
        ----------
        gain : float
            Loop gain closing the positive loop [-] (1 = the linear model; N(A) for a
            describing-function gain).
        """
        return _sort(np.linalg.eigvals(self.A + gain * self.B @ self.C))

    def zpk_string(self) -> str:
        """G(s) printed in the style of Eqs. 30-31."""
        return f"{self.gain:.4g} {_factors(self.zeros)} / {_factors(self.poles)}"

    def to_dict(self) -> dict:
        """``gain`` and ``zeros``/``poles`` as ``[re, im]`` [rad/s] (the ``df --json`` ``G``)."""
        return {
            "gain": self.gain,
            "zeros": [[float(z.real), float(z.imag)] for z in self.zeros],
            "poles": [[float(p.real), float(p.imag)] for p in self.poles],
            **saved_fields(self),
        }

    def summary(self) -> str:
        return (
            f"G(s), {self.case} case ({self.state} in and out, entries "
            f"{', '.join(f'df{r[1:]}/d{self.state}' for r in self.routed)} routed): "
            f"{self.zpk_string()}; open-loop RHP poles {self.open_loop_rhp_poles}"
        )

    def to_frame(self):
        """Poles and zeros with frequency [Hz] and damping ratio."""
        import pandas as pd

        rows = []
        for kind, roots in (("pole", self.poles), ("zero", self.zeros)):
            for r in roots:
                mag = abs(r)
                rows.append(
                    {
                        "kind": kind,
                        "re [rad/s]": float(r.real),
                        "im [rad/s]": float(r.imag),
                        "f [Hz]": float(abs(r.imag) / (2 * np.pi)),
                        "damping [-]": float(-r.real / mag) if mag > 0 else None,
                    }
                )
        return pd.DataFrame(rows)

    def plot(self):
        """Bode diagram of G(jω)."""
        from ..plotting.common import new_figure

        w = frequency_grid(self)
        g = self.freqresp(w)
        fig, (a1, a2) = new_figure(2, 1, sharex=True, figsize=(6.5, 5))
        a1.semilogx(w, 20 * np.log10(np.abs(g) + 1e-300), lw=0.8)
        a2.semilogx(w, np.degrees(np.unwrap(np.angle(g))), lw=0.8)
        a1.set_ylabel("|G| [dB]")
        a2.set_ylabel("phase [deg]")
        a2.set_xlabel("ω [rad/s]")
        a1.set_title(f"Bode of G(s), {self.case} case", fontsize=9)
        for ax in (a1, a2):
            ax.grid(True, which="both", alpha=0.3)
        return fig


def _conjugate_symmetric(roots: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Roots of a real polynomial with exact symmetry: a root within ``tol`` (relative) of the
    real axis becomes real; every other root is paired with its nearest conjugate and both are
    replaced by their mean (an unpaired complex root is an error)."""
    r = np.asarray(roots, dtype=complex)
    out: list[complex] = []
    used = np.zeros(r.size, bool)
    for i, x in enumerate(r):
        if used[i]:
            continue
        used[i] = True
        if abs(x.imag) <= tol * max(1.0, abs(x)):
            out.append(complex(x.real, 0.0))
            continue
        d = np.where(used, np.inf, np.abs(r - x.conjugate()))
        j = int(np.argmin(d))
        if not np.isfinite(d[j]) or d[j] > 1e-6 * max(1.0, abs(x)):
            raise LspumpError(f"root {x:.6g} has no conjugate partner: not a real system")
        used[j] = True
        m = 0.5 * (x + r[j].conjugate())
        out += [m, m.conjugate()]
    return np.array(out, dtype=complex)


def _sort(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=complex)
    return v[np.lexsort((v.imag, np.abs(v)))]


def _factors(roots: np.ndarray) -> str:
    out = []
    used = np.zeros(roots.size, bool)
    for i, r in enumerate(roots):
        if used[i]:
            continue
        used[i] = True
        if abs(r.imag) < 1e-9 * max(1.0, abs(r)):
            out.append(f"(s{'+' if -r.real >= 0 else '-'}{abs(r.real):.4g})")
        else:
            for j in range(i + 1, roots.size):
                if not used[j] and abs(roots[j] - r.conjugate()) < 1e-6 * abs(r):
                    used[j] = True
                    break
            b, c = -2 * r.real, abs(r) ** 2
            out.append(f"(s^2{'+' if b >= 0 else '-'}{abs(b):.4g}s+{c:.4g})")
    return "".join(out) or "1"


def loop_transfer(
    op: OperatingPoint,
    case: str = "actuator",
    *,
    routing: str = "thesis",
    A: np.ndarray | None = None,
) -> LoopTransfer:
    """Build G(s) for a saturation ``case`` at operating point ``op`` (Eq. 32).

    Parameters
    ----------
    op : OperatingPoint
        The equilibrium to linearize at (:func:`~lspump.solve.operating_point.trim`).
    case : {"actuator", "spool"}
        Saturated quantity: actuator position x6 (Eq. 31) or PDFCV position x4 (Eq. 30).
    routing : {"thesis", "column"} or list of state names
        Which rows of the saturated state's Jacobian column go into B: the reconciliation R7
        default, the whole column, or an explicit list of the rows' state names (``["x1"]``).
    A : ndarray, optional
        Jacobian to break (default: exact Jacobian at ``op``; pass the App. B one to compare).
    """
    if not isinstance(op, OperatingPoint):
        raise LspumpTypeError(
            f"loop_transfer: op must be an OperatingPoint (lspump.trim(p)), got {type(op).__name__}"
        )
    case = choice(case, "case", sorted(CASES))
    if isinstance(routing, str) and routing not in ("thesis", "column"):
        raise LspumpError(
            f"routing must be 'thesis', 'column' or a list of state names, got {routing!r}"
            + did_you_mean(routing, ("thesis", "column")),
            argument="routing",
            value=routing,
            valid="'thesis', 'column' or a list of state names",
        )
    names = op.free_names  # every state but the drift states (parameters here)
    breaks = op.params.system.loop_breaks()  # the components' saturations (the pump's: CASES)
    if case not in breaks:
        raise LspumpError(
            f"the system has no loop-break point {case!r}; its cases: {', '.join(breaks)}",
            argument="case",
            value=case,
            valid=", ".join(breaks),
        )
    state, default_rows = breaks[case]
    k = names.index(state)
    J = op.free_jacobian() if A is None else array(A, "A", shape=(len(names), len(names)))
    if routing == "thesis":
        rows = list(default_rows)
    elif routing == "column":
        # every row with an entry in the state's column but the state's own (kinematic) row
        # (the rule was once written positionally as "the row before", which in the test-bed
        # circuit's spool case dropped df2/dx4 itself; in the motor circuit both rules agree)
        rows = [names[i] for i in range(len(names)) if J[i, k] != 0 and i != k]
    else:
        rows = list(routing)
        bad = [r for r in rows if r not in names]
        if bad:
            raise LspumpError(f"routing rows {bad} are not states ({', '.join(names)})")
    Ap = J.copy()
    B = np.zeros((len(names), 1))
    for r in rows:
        i = names.index(r)
        B[i, 0] = J[i, k]
        Ap[i, k] = 0.0
    C = np.zeros((1, len(names)))
    C[0, k] = 1.0
    return LoopTransfer(case, state, tuple(rows), Ap, B, C, op)


def frequency_grid(G, w_min: float = 1e-2, w_max: float = 1e6, n: int = 6000) -> np.ndarray:
    """Log grid [rad/s] refined around every lightly damped pole and zero of ``G`` (so no
    resonance is missed).

    Parameters
    ----------
    G : LoopTransfer
        The loop (its poles and zeros refine the grid).
    w_min, w_max : float
        Grid range [rad/s], 0 < ``w_min`` < ``w_max``.
    n : int
        Points of the base logarithmic grid, >= 2.
    """
    w = [np.geomspace(w_min, w_max, n)]
    for r in np.concatenate([G.poles, G.zeros]):
        wi, si = abs(r.imag), abs(r.real)
        if wi > w_min:
            half = max(20 * si, 1e-3 * wi)
            w.append(np.linspace(max(w_min, wi - half), min(w_max, wi + half), 801))
    return np.unique(np.concatenate(w))
