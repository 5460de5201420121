"""Linear model order reduction of the loop-broken G(s) (Ch. 5.2, Eq. 32; Ch. 8 item 2;
lspump extension): balanced truncation and modal truncation, their H-infinity error and their
error on the describing-function prediction.

* **Balanced truncation** of the stable part. G(s) may have unstable poles (the thesis's
  Eq. 31 has +0.172, lspump's thesis actuator case +0.125; scenario 2's loops more): the
  realisation is split by an ordered real Schur form and a Sylvester equation into
  G = G_s + G_u (stable + antistable, decoupled exactly), G_s is balanced and truncated
  through python-control (``control.balred``, SLICOT AB09AD) and G_u is kept whole. The
  Hankel singular values σ_i are those of G_s (``control.hsvd``); the error obeys
  σ_{r+1} <= ||G − G_r||_∞ <= 2 Σ_{i>r} σ_i (Glover 1984), checked in the tests.
* **Modal truncation**: the fastest poles of G (the spool pair near 5040 rad/s, the control
  chamber / actuator pair near 880 rad/s, ...) are dropped, complex pairs together, in the
  real modal form; no static correction (D stays 0, so the reduced model is again a
  ``LoopTransfer``).

The reduced G_r(s) is a :class:`~lspump.stability.loop.LoopTransfer` (``.ss``, ``.tf`` for
python-control; ``op`` is ``None`` and its states are the balanced or modal coordinates),
analysed by the same :func:`~lspump.stability.describing.analyze` with the saturation of the
full model. Errors: ``hinf_rel`` = sup_ω |G − G_r| / sup_ω |G| (frequency sweep refined at the
peak; the unstable parts cancel exactly, so the error is a stable system's H∞ norm), and the
relative change of the predicted limit cycle's frequency and amplitude.

References: Moore, IEEE TAC 26 (1981) 17-32; Glover, Int. J. Control 39 (1984) 1115-1193;
Varga, *Model reduction software in the SLICOT library* (2001); Skogestad & Postlethwaite,
*Multivariable Feedback Control* (2005) Ch. 11.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._check import choice, integer
from ..errors import LspumpError, LspumpTypeError
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, saved_fields
from ..solve.operating_point import OperatingPoint, trim
from ..stability.describing import analyze, saturation_for
from ..stability.loop import CASES, LoopTransfer, frequency_grid, loop_transfer

__all__ = [
    "METHODS",
    "LinearReduction",
    "DFComparison",
    "stable_unstable_split",
    "hankel_singular_values",
    "balanced_truncation",
    "modal_truncation",
    "linf_norm",
    "reduce_loop",
    "reduce_linear",
]

METHODS = ("balanced", "modal")


def _scaled(G: LoopTransfer):
    """The state-scaled realisation of G (that of ``G.ss``) as arrays."""
    ss = G.ss
    return np.asarray(ss.A, float), np.asarray(ss.B, float), np.asarray(ss.C, float)


def stable_unstable_split(A, B, C, *, tol: float = 0.0):
    """``((A_s, B_s, C_s), (A_u, B_u, C_u))`` with C(sI−A)⁻¹B = G_s(s) + G_u(s), A_s the poles
    with Re < ``tol`` [rad/s] and A_u the others, decoupled exactly (ordered real Schur form
    plus the Sylvester equation T11 X − X T22 = T12).

    Parameters
    ----------
    A : ndarray
        State matrix (n, n) [1/s].
    B : ndarray
        Input matrix (n, 1).
    C : ndarray
        Output matrix (1, n).
    tol : float
        Real-part threshold between stable and unstable poles [rad/s].
    """
    from scipy.linalg import schur, solve_sylvester

    A = np.asarray(A, float)
    T, U, ns = schur(A, output="real", sort=lambda re, im: re < tol)
    B2, C2 = U.T @ B, C @ U
    empty = (T[:0, :0], B2[:0], C2[:, :0])
    if ns == A.shape[0]:
        return (T, B2, C2), empty
    if ns == 0:
        return empty, (T, B2, C2)
    T11, T12, T22 = T[:ns, :ns], T[:ns, ns:], T[ns:, ns:]
    X = solve_sylvester(T11, -T22, T12)
    Bs = B2[:ns] + X @ B2[ns:]
    Cu = C2[:, ns:] - C2[:, :ns] @ X
    return (T11, Bs, C2[:, :ns]), (T22, B2[ns:], Cu)


def hankel_singular_values(G) -> np.ndarray:
    """Hankel singular values of the stable part of ``G`` (a LoopTransfer or a
    ``control.StateSpace``), largest first, through ``control.hsvd`` [units of G].

    Parameters
    ----------
    G : LoopTransfer or control.StateSpace
        The system.
    """
    if not isinstance(G, LoopTransfer) and not all(hasattr(G, k) for k in "ABC"):
        raise LspumpTypeError(
            "hankel_singular_values: G must be a LoopTransfer (lspump.loop_transfer(op, case)) "
            f"or a control.StateSpace, got {type(G).__name__}"
        )
    import control

    if isinstance(G, LoopTransfer):
        A, B, C = _scaled(G)
    else:
        A, B, C = (np.asarray(getattr(G, k), float) for k in "ABC")
    (As, Bs, Cs), _ = stable_unstable_split(A, B, C)
    if As.shape[0] == 0:
        return np.zeros(0)
    return np.asarray(
        control.hsvd(control.ss(As, Bs, Cs, np.zeros((Cs.shape[0], Bs.shape[1])))), float
    )


def balanced_truncation(A, B, C, order: int):
    """``(A_r, B_r, C_r, hsv, n_unstable)``: the antistable part kept, the stable part balanced
    and truncated to ``order − n_unstable`` states (``control.balred``, method
    ``"truncate"``).

    Parameters
    ----------
    A : ndarray
        State matrix (n, n) [1/s].
    B : ndarray
        Input matrix (n, 1).
    C : ndarray
        Output matrix (1, n).
    order : int
        Reduced order, >= the number of unstable poles.
    """
    import control

    (As, Bs, Cs), (Au, Bu, Cu) = stable_unstable_split(A, B, C)
    nu = Au.shape[0]
    if order < nu:
        raise LspumpError(
            f"order {order} is below the {nu} unstable poles of G(s), which "
            f"balanced truncation keeps: use an order of at least {nu}"
        )
    ns_keep = order - nu
    D0 = np.zeros((Cs.shape[0], Bs.shape[1]))
    if As.shape[0]:
        sys_s = control.ss(As, Bs, Cs, D0)
        hsv = np.asarray(control.hsvd(sys_s), float)
        if ns_keep >= As.shape[0]:
            Ar, Br, Cr = As, Bs, Cs
        elif ns_keep == 0:
            Ar, Br, Cr = As[:0, :0], Bs[:0], Cs[:, :0]
        else:
            red = control.balred(sys_s, ns_keep, method="truncate")
            Ar, Br, Cr = (np.asarray(getattr(red, k), float) for k in "ABC")
    else:
        hsv = np.zeros(0)
        Ar, Br, Cr = As, Bs, Cs
    n = Ar.shape[0] + nu
    A_r = np.zeros((n, n))
    A_r[: Ar.shape[0], : Ar.shape[0]] = Ar
    A_r[Ar.shape[0] :, Ar.shape[0] :] = Au
    return A_r, np.vstack([Br, Bu]), np.hstack([Cr, Cu]), hsv, nu


def modal_truncation(A, B, C, order: int):
    """``(A_r, B_r, C_r, kept, dropped)``: the ``order`` slowest poles (by |λ|) of A in real
    modal form (2x2 blocks for complex pairs), the fastest dropped.

    Parameters
    ----------
    A : ndarray
        State matrix (n, n) [1/s].
    B : ndarray
        Input matrix (n, 1).
    C : ndarray
        Output matrix (1, n).
    order : int
        Reduced order, 1 .. n.
    """
    A = np.asarray(A, float)
    lam, V = np.linalg.eig(A)
    idx = np.argsort(np.abs(lam), kind="stable")
    lam, V = lam[idx], V[:, idx]
    cols, kept, blocks = [], [], []
    i = 0
    used = np.zeros(lam.size, bool)
    groups = []
    while i < lam.size:
        if used[i]:
            i += 1
            continue
        used[i] = True
        if abs(lam[i].imag) > 1e-9 * max(1.0, abs(lam[i])):
            j = next(
                (
                    k
                    for k in range(lam.size)
                    if not used[k] and abs(lam[k] - lam[i].conjugate()) <= 1e-6 * abs(lam[i])
                ),
                None,
            )
            if j is None:
                raise LspumpError("modal truncation: a complex pole without its conjugate")
            used[j] = True
            groups.append((i, True))
        else:
            groups.append((i, False))
        i += 1
    n = 0
    dropped = []
    for gi, cplx in groups:
        size = 2 if cplx else 1
        if n + size <= order:
            if cplx:
                v = V[:, gi]
                cols += [v.real, v.imag]
                a, b = lam[gi].real, lam[gi].imag
                blocks.append(np.array([[a, b], [-b, a]]))
                kept += [lam[gi], lam[gi].conjugate()]
            else:
                cols.append(V[:, gi].real)
                blocks.append(np.array([[lam[gi].real]]))
                kept.append(lam[gi])
            n += size
        else:
            if n < order:
                raise LspumpError(
                    f"order {order} splits the complex pole pair "
                    f"{lam[gi].real:.4g} ± {abs(lam[gi].imag):.4g}j rad/s: use "
                    f"order {n} or {n + 2}"
                )
            dropped += [lam[gi], lam[gi].conjugate()] if cplx else [lam[gi]]
    if n != order:
        raise LspumpError(f"order must be 1..{A.shape[0]}, got {order}")
    # project with the full modal basis so the kept modes decouple from the dropped ones
    Vfull = []
    for gi, cplx in groups:
        v = V[:, gi]
        Vfull += [v.real, v.imag] if cplx else [v.real]
    T = np.column_stack(Vfull)
    Ti = np.linalg.inv(T)
    Am = Ti @ A @ T
    Bm, Cm = Ti @ B, C @ T
    return (
        Am[:order, :order],
        Bm[:order],
        Cm[:, :order],
        np.array(kept),
        np.array(dropped, dtype=complex),
    )


def linf_norm(freqresp, w: np.ndarray) -> tuple[float, float]:
    """``(sup_ω |H(jω)|, ω at the peak)`` [rad/s] of a frequency response function ``freqresp``
    on the grid ``w`` [rad/s], the peak refined by a bounded Brent search between its grid
    neighbours.

    Parameters
    ----------
    freqresp : callable
        ``freqresp(w)`` -> complex response on the grid ``w`` [rad/s].
    w : ndarray
        Frequency grid [rad/s], increasing.
    """
    from scipy.optimize import minimize_scalar

    mag = np.abs(freqresp(w))
    k = int(np.argmax(mag))
    lo, hi = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
    best = (float(mag[k]), float(w[k]))
    if hi > lo:
        r = minimize_scalar(
            lambda x: -abs(freqresp(np.array([x]))[0]),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-10 * hi},
        )
        if -r.fun > best[0]:
            best = (float(-r.fun), float(r.x))
    return best


@dataclass(frozen=True)
class DFComparison:
    """The DF prediction (the stable limit cycle of largest amplitude) of G_r against G's:
    whether each predicts one, whether the verdicts agree, the cycles' ω [rad/s] and amplitude
    [m] (``None`` without one), their relative errors (``None`` unless both predict one) and
    the number of intersections of each."""

    predicted_full: bool
    predicted_reduced: bool
    verdict_agrees: bool
    frequency_rel: float | None = None
    amplitude_rel: float | None = None
    omega_full: float | None = None
    omega_reduced: float | None = None
    amplitude_full: float | None = None
    amplitude_reduced: float | None = None
    intersections_full: int = 0
    intersections_reduced: int = 0

    def to_dict(self) -> dict:
        """The ``error.df`` object of ``lspump reduce --json``."""
        return dataclasses.asdict(self)


@dataclass
class LinearReduction(Result):
    """A reduced G_r(s) of one saturation case and its errors against the full G(s).

    Attributes
    ----------
    G, G_r : LoopTransfer
        Full and reduced loop-broken transfer functions (positive loop, Ch. 5.2).
    method : {"balanced", "modal"}
    order, full_order : int
    hsv : ndarray or None
        Hankel singular values of G's stable part (balanced) [m/m].
    n_unstable : int
        Unstable poles of G (kept by balanced truncation).
    dropped_poles : ndarray
        Poles removed (modal) [rad/s].
    hinf_rel, hinf_abs, hinf_omega : float
        ||G − G_r||_∞ / ||G||_∞, ||G − G_r||_∞, and ω at the peak [rad/s].
    bound : float or None
        Balanced truncation's error bound 2 Σ_{i>r} σ_i.
    df_full, df_reduced : DescribingFunctionAnalysis or None
        DF analyses with the full model's saturation (``None``: no linear range).
    """

    G: LoopTransfer
    G_r: LoopTransfer
    method: str
    order: int
    full_order: int
    hsv: np.ndarray | None
    n_unstable: int
    dropped_poles: np.ndarray
    hinf_rel: float
    hinf_abs: float
    hinf_omega: float
    bound: float | None
    df_full: Any = field(default=None, repr=False)
    df_reduced: Any = field(default=None, repr=False)
    parameter_set: str = ""

    @property
    def case(self) -> str:
        return self.G.case

    @property
    def eigenvalues(self) -> np.ndarray:
        """Poles of the reduced loop closed (u = y): the reduced model's approximation of the
        Jacobian's eigenvalues [rad/s]."""
        return self.G_r.closed_loop_poles(1.0)

    @staticmethod
    def _prediction(df):
        if df is None:
            return None
        st = [i for i in df.intersections if i.stable]
        return max(st, key=lambda i: i.amplitude) if st else None

    @property
    def df_error(self) -> DFComparison:
        """The DF prediction (stable limit cycle of largest amplitude) of G_r against G's
        (:class:`DFComparison`)."""
        a, b = self._prediction(self.df_full), self._prediction(self.df_reduced)
        return DFComparison(
            a is not None,
            b is not None,
            (a is None) == (b is None),
            (b.omega - a.omega) / a.omega if a is not None and b is not None else None,
            (b.amplitude - a.amplitude) / a.amplitude if a is not None and b is not None else None,
            None if a is None else a.omega,
            None if b is None else b.omega,
            None if a is None else a.amplitude,
            None if b is None else b.amplitude,
            0 if self.df_full is None else len(self.df_full.intersections),
            0 if self.df_reduced is None else len(self.df_reduced.intersections),
        )

    def to_dict(self) -> dict:
        """The ``lspump reduce --json`` document of a linear method (docs/future-work.md),
        with the saved ``fields`` (G, G_r, the DF analyses) :meth:`from_dict` rebuilds the
        reduction from."""
        return {
            "parameter_set": self.parameter_set,
            "method": self.method,
            "order": self.order,
            "full_order": self.full_order,
            "case": self.case,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "poles": [[float(e.real), float(e.imag)] for e in self.G_r.poles],
            "poles_full": [[float(e.real), float(e.imag)] for e in self.G.poles],
            "hankel_singular_values": None if self.hsv is None else [float(v) for v in self.hsv],
            "unstable_poles_kept": self.n_unstable,
            "dropped_poles": [[float(e.real), float(e.imag)] for e in self.dropped_poles],
            "error": {
                "hinf_rel": self.hinf_rel,
                "hinf_abs": self.hinf_abs,
                "hinf_omega": self.hinf_omega,
                "bound": self.bound,
                "df": self.df_error.to_dict(),
            },
            **saved_fields(self),
        }

    def summary(self) -> str:
        e = self.df_error
        lines = [
            f"{self.method} truncation of G(s), {self.case} case"
            f"{' of ' + self.parameter_set if self.parameter_set else ''}: order "
            f"{self.full_order} -> {self.order}"
            + (f" ({self.n_unstable} unstable poles kept)" if self.n_unstable else ""),
            f"  ||G - G_r||_inf / ||G||_inf = {self.hinf_rel:.3e} (peak at "
            f"{self.hinf_omega:.4g} rad/s)"
            + (
                f"; bound 2 sum sigma = {self.bound / self._ginf:.3e} relative"
                if self.bound is not None
                else ""
            ),
        ]
        if self.hsv is not None:
            lines.append("  Hankel singular values: " + ", ".join(f"{v:.4g}" for v in self.hsv))
        if e.predicted_full or e.predicted_reduced:
            f = lambda v, u="": "-" if v is None else f"{v:.4g}{u}"  # noqa: E731
            lines.append(
                f"  DF limit cycle: full {f(e.omega_full, ' rad/s')} / "
                f"{f(e.amplitude_full)}, reduced {f(e.omega_reduced, ' rad/s')} "
                f"/ {f(e.amplitude_reduced)}; frequency error "
                f"{f(e.frequency_rel)}, amplitude error {f(e.amplitude_rel)}"
            )
        else:
            lines.append("  DF: no stable limit cycle predicted by either model")
        return "\n".join(lines)

    @property
    def _ginf(self) -> float:
        return self.hinf_abs / self.hinf_rel if self.hinf_rel > 0 else math.inf

    def to_frame(self):
        """Bode data of G, G_r and the error on the frequency grid."""
        import pandas as pd

        w = self._grid()
        g, gr = self.G.freqresp(w), self.G_r.freqresp(w)
        return pd.DataFrame(
            {
                "omega [rad/s]": w,
                "|G|": np.abs(g),
                "|G_r|": np.abs(gr),
                "|G - G_r|": np.abs(g - gr),
                "phase G [deg]": np.degrees(np.unwrap(np.angle(g))),
                "phase G_r [deg]": np.degrees(np.unwrap(np.angle(gr))),
            }
        )

    def _grid(self) -> np.ndarray:
        return np.unique(
            np.concatenate([frequency_grid(self.G, n=1500), frequency_grid(self.G_r, n=300)])
        )

    def plot(self):
        """Bode diagram of G, G_r and |G − G_r| (a matplotlib Figure)."""
        from ..plotting.reduce import plot_linear_reduction

        return plot_linear_reduction(self)


def _reduced_loop(G: LoopTransfer, A, B, C) -> LoopTransfer:
    return LoopTransfer(
        G.case,
        G.state,
        G.routed,
        np.asarray(A, float),
        np.asarray(B, float),
        np.asarray(C, float),
        None,  # type: ignore[arg-type]  # no operating point: reduced states
    )


def reduce_loop(
    G: LoopTransfer,
    order: int,
    method: str = "balanced",
    *,
    df: bool = True,
    parameter_set: str = "",
) -> LinearReduction:
    """Reduce G(s) to ``order`` states by ``method`` and measure the errors (module docstring).

    Parameters
    ----------
    G : LoopTransfer
        The full loop (``lspump.loop_transfer(op, case)``).
    order : int
        1 .. n − 1 (n = G's order; n returns G itself).
    method : {"balanced", "modal"}
    df : bool
        Also run the describing-function analysis on both (needs the case's linear range).
    parameter_set : str
        Name recorded in the result.
    """
    if not isinstance(G, LoopTransfer):
        raise LspumpTypeError(
            f"reduce_loop: G must be a LoopTransfer (lspump.loop_transfer(op, "
            f"case)), got {type(G).__name__}"
        )
    method = choice(method, "method", METHODS)
    n = G.A.shape[0]
    order = integer(order, "order", lo=1, hi=n)
    A, B, C = _scaled(G)
    hsv, bound, dropped, nu = None, None, np.zeros(0, complex), 0
    if method == "balanced":
        Ar, Br, Cr, hsv, nu = balanced_truncation(A, B, C, order)
        ns_keep = order - nu
        bound = float(2 * hsv[ns_keep:].sum()) if hsv.size else 0.0
    else:
        Ar, Br, Cr, _, dropped = modal_truncation(A, B, C, order)
        nu = int(np.sum(np.linalg.eigvals(A).real >= 0))
    Gr = _reduced_loop(G, Ar, Br, Cr)
    w = np.unique(np.concatenate([frequency_grid(G), frequency_grid(Gr)]))
    g_inf, _ = linf_norm(G.freqresp, w)
    e_inf, e_w = linf_norm(lambda x: G.freqresp(x) - Gr.freqresp(x), w)
    df_full = df_red = None
    if df:
        try:
            sat = saturation_for(G)
        except LspumpError:
            sat = None
        if sat is not None:
            df_full, df_red = analyze(G, sat), analyze(Gr, sat)
    return LinearReduction(
        G,
        Gr,
        method,
        int(order),
        n,
        hsv,
        nu,
        dropped,
        float(e_inf / g_inf) if g_inf > 0 else 0.0,
        float(e_inf),
        e_w,
        bound,
        df_full,
        df_red,
        parameter_set,
    )


def reduce_linear(
    p: Parameters | ParameterSet | OperatingPoint,
    order: int,
    method: str = "balanced",
    *,
    case: str = "spool",
    df: bool = True,
) -> LinearReduction:
    """:func:`reduce_loop` of the loop ``case`` at the operating point of ``p`` (trimmed).

    Parameters
    ----------
    p : Parameters, ParameterSet or OperatingPoint
        The design (trimmed) or its operating point.
    order : int
        Reduced order, 1 .. n − 1.
    method : {"balanced", "modal"}
        Balanced truncation or modal truncation.
    case : {"actuator", "spool"}
        The saturation case whose loop G(s) is reduced.
    df : bool
        Also run the describing-function analysis on the full and the reduced loop.
    """
    case = choice(case, "case", sorted(CASES))
    if isinstance(p, OperatingPoint):
        op = p
        name = p.parameter_set
    else:
        params, name = as_params(p, "reduce_linear: p")
        op = trim(params)
    return reduce_loop(loop_transfer(op, case), order, method, df=df, parameter_set=name)
