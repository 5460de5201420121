"""Describing functions (Ch. 5.1, Eq. 29, App. A) and the limit-cycle analysis (Ch. 5-6).

Nonlinearities (input: deviation of the saturated quantity from the operating point):

* :class:`Saturation` with limits ``lo < 0 < hi`` and slope ``k``. The symmetric form is
  Eq. 29; the biased (asymmetric) form is exact for a zero-mean sinusoid: the sine coefficient
  of the first harmonic is the mean of the two symmetric ones, N = [N_29(A; hi) + N_29(A; −lo)]/2
  (the operating point is not centred between the stops);
* :class:`DeadZone` (closed-centre valve, Ch. 8);
* :class:`StaticNonlinearity`: any static odd nonlinearity, first harmonic by quadrature.

A limit cycle of the positive loop (Ch. 5.2) solves G(jω) N(A) = 1. N is real here, so
:func:`analyze` finds every ω where Im G(jω) = 0 by bracketing and Brent's method on a dense
logarithmic grid, keeps those where 1/Re G(jω) is a value N takes, and solves for A. Its
stability follows Loeb's criterion (equivalent to the encirclement rule of Ch. 5.1, Slotine &
Li): the quasi-linear loop gain N(A) is applied to the linear model and the eigenvalue pair
near jω* must move into the left half plane when A grows. The encirclement rule itself is
reported too, generalised to open-loop unstable G (``stable_nyquist``: Z = P − N_ccw is zero
just above the amplitude and not just below); it also sees modes far from ω*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np
from scipy.optimize import brentq

from .._check import choice, positive, real
from ..errors import LspumpError, LspumpTypeError
from ..results import Result, from_saved_fields, saved_fields
from .loop import LoopTransfer, frequency_grid

__all__ = [
    "Nonlinearity",
    "Saturation",
    "DeadZone",
    "StaticNonlinearity",
    "Intersection",
    "DescribingFunctionAnalysis",
    "analyze",
    "saturation_for",
    "frequency_grid",
    "winding_number",
    "nyquist_closed_loop_stable",
    "filtering_metrics",
]


def _sat_sym(A: np.ndarray, a: float, k: float) -> np.ndarray:
    """Eq. 29: N(A) = 2k/π [asin(a/A) + (a/A) sqrt(1 − a²/A²)] for A > a, else k."""
    A = np.asarray(A, dtype=float)
    r = np.clip(a / np.maximum(A, 1e-300), 0.0, 1.0)
    return np.where(A <= a, k, 2 * k / np.pi * (np.arcsin(r) + r * np.sqrt(1 - r * r)))


class Nonlinearity(Protocol):
    """What :func:`analyze` needs of a static nonlinearity (:class:`Saturation`,
    :class:`DeadZone`, :class:`StaticNonlinearity`)."""

    @property
    def label(self) -> str: ...

    @property
    def a_min(self) -> float:
        """The amplitude below which N(A) is constant [units of the input]."""
        ...

    def __call__(self, x: Any) -> Any: ...

    def N(self, A: Any) -> Any:
        """The describing function N(A) [-] at amplitudes ``A``."""
        ...

    def derivative(self, x: Any) -> Any: ...


@dataclass(frozen=True)
class Saturation:
    """Saturation of a deviation: output k·clip(x, lo, hi) (lo < 0 < hi) [units of x].

    Parameters
    ----------
    lo, hi : float
        Lower and upper limit of the deviation [units of x], ``lo < 0 < hi``.
    k : float
        Slope between the limits [-], > 0.
    symmetric : bool
        Use the symmetric N(A) of Eq. 29 (``lo = -hi``); otherwise the biased form.
    """

    lo: float
    hi: float
    k: float = 1.0
    symmetric: bool = False

    def __post_init__(self):
        if not (self.lo < 0 < self.hi) or not math.isfinite(self.lo + self.hi):
            raise LspumpError(
                f"saturation limits must satisfy lo < 0 < hi, got ({self.lo}, "
                f"{self.hi}): the operating point lies outside its stops"
            )
        positive(self.k, "saturation slope k")

    @classmethod
    def centered(cls, a: float, k: float = 1.0) -> "Saturation":
        """The symmetric saturation of Eq. 29 with linear range a.

        Parameters
        ----------
        a : float
            Linear range ``a`` of Eq. 29 [units of x], > 0: the limits are ``-a`` and ``a``.
        k : float
            Slope in the linear range [-], > 0.
        """
        return cls(-a, a, k, True)

    @property
    def a_min(self) -> float:
        return min(self.hi, -self.lo)

    def __call__(self, x):
        return self.k * np.clip(x, self.lo, self.hi)

    def N(self, A):
        """Describing function N(A) (real, 0 < N <= k).

        Parameters
        ----------
        A : float or array_like
            Amplitude of the sinusoidal input [units of x], > 0; the biased form averages the
            symmetric N of both limits.
        """
        if self.symmetric:
            return _sat_sym(A, self.hi, self.k)
        return 0.5 * (_sat_sym(A, self.hi, self.k) + _sat_sym(A, -self.lo, self.k))

    def derivative(self, x):
        """The slope of the saturation at ``x``: ``k`` inside ``(lo, hi)``, else 0.

        Parameters
        ----------
        x : float or array_like
            Input deviation [units of x].
        """
        return np.where((x > self.lo) & (x < self.hi), self.k, 0.0)

    @property
    def label(self) -> str:
        form = "symmetric (Eq. 29)" if self.symmetric else "biased"
        return f"saturation, {form}, limits [{self.lo:.4g}, {self.hi:.4g}], slope {self.k:g}"


@dataclass(frozen=True)
class DeadZone:
    """Dead zone of half-width ``delta`` and slope ``k`` (closed-centre spool, Ch. 8).

    Parameters
    ----------
    delta : float
        Half-width of the dead zone [units of x], > 0.
    k : float
        Slope outside the dead zone [-], > 0.
    """

    delta: float
    k: float = 1.0

    def __post_init__(self):
        positive(self.delta, "dead zone delta")
        positive(self.k, "dead zone slope k")

    @property
    def a_min(self) -> float:
        return self.delta

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        return self.k * np.sign(x) * np.maximum(np.abs(x) - self.delta, 0.0)

    def N(self, A):
        """N(A) = k [1 − (2/π)(asin(δ/A) + (δ/A) sqrt(1 − δ²/A²))] for A > δ, else 0.

        Parameters
        ----------
        A : float or array_like
            Amplitude of the sinusoidal input [units of x], > 0.
        """
        return self.k - _sat_sym(A, self.delta, self.k)

    def derivative(self, x):
        """The slope of the dead zone at ``x``: ``k`` outside ``[-delta, delta]``, else 0.

        Parameters
        ----------
        x : float or array_like
            Input deviation [units of x].
        """
        return np.where(np.abs(x) > self.delta, self.k, 0.0)

    @property
    def label(self) -> str:
        return f"dead zone, half-width {self.delta:.4g}, slope {self.k:g}"


@dataclass(frozen=True)
class StaticNonlinearity:
    """Any static nonlinearity ``fn``; N(A) is the first-harmonic sine coefficient over A
    (App. A), computed by the trapezoidal rule on ``n`` points (spectrally accurate).

    Parameters
    ----------
    fn : callable
        ``fn(x)`` on arrays: the output for input deviation ``x`` [units of x].
    n : int
        Points of the trapezoidal rule over one period (the default resolves a sharp
        nonlinearity; the rule is spectrally accurate for a smooth one).
    a_min : float
        The amplitude scale of ``fn`` (its linear range, where it has one) [units of x],
        >= 0; the amplitude search of :func:`analyze` spans 1e-3 .. 1e6 times it (times 1
        when 0).
    label : str
        Name shown in summaries and plots.
    """

    fn: Callable
    n: int = 4096
    a_min: float = 0.0
    label: str = "static nonlinearity"

    def __call__(self, x):
        return self.fn(np.asarray(x, dtype=float))

    def N(self, A):
        """Describing function N(A) [-]: the first-harmonic sine coefficient of ``fn(A sin θ)`` over A.

        Parameters
        ----------
        A : float or array_like
            Amplitude of the sinusoidal input [units of x], > 0.
        """
        A = np.atleast_1d(np.asarray(A, dtype=float))
        th = np.linspace(0, 2 * np.pi, self.n, endpoint=False)
        s = np.sin(th)
        w = self.fn(A[:, None] * s[None, :])
        b1 = 2.0 * (w * s[None, :]).mean(axis=1)
        out = b1 / A
        return out if out.size > 1 else out[0]

    def derivative(self, x, h=1e-7):
        """Slope of ``fn`` at ``x`` by a central difference.

        Parameters
        ----------
        x : float or array_like
            Input deviation [units of x].
        h : float
            Half-width of the central difference [units of x], > 0.
        """
        x = np.asarray(x, dtype=float)
        return (self.fn(x + h) - self.fn(x - h)) / (2 * h)


# ---------------------------------------------------------------------- analysis results
@dataclass(frozen=True)
class Intersection:
    """One solution of G(jω) N(A) = 1.

    Attributes
    ----------
    omega : float
        Frequency of the predicted limit cycle [rad/s].
    amplitude : float
        Its amplitude [units of the saturated quantity: m].
    N : float
        Describing-function gain at that amplitude [-].
    stable : bool
        Loeb criterion: the mode crossing near jω* makes the cycle stable.
    stable_nyquist : bool
        The encirclement rule generalised to open-loop right-half-plane poles (all modes).
    encirclements : int
        Counter-clockwise encirclements of 1/N(1.02 A) by G(jω).
    """

    omega: float  # rad/s
    amplitude: float  # units of the saturated quantity (m)
    N: float
    stable: bool  # Loeb criterion (the mode crossing near jω*)
    stable_nyquist: bool  # encirclement rule generalised to open-loop RHP poles (all modes)
    encirclements: int  # counter-clockwise encirclements of 1/N(A·1.02) by G(jω)

    @property
    def frequency_hz(self) -> float:
        return self.omega / (2 * math.pi)

    def to_dict(self) -> dict:
        return {
            "omega": self.omega,
            "frequency_hz": self.frequency_hz,
            "amplitude": self.amplitude,
            "N": self.N,
            "stable": self.stable,
            "stable_nyquist": self.stable_nyquist,
            "encirclements": self.encirclements,
        }


@dataclass
class DescribingFunctionAnalysis(Result):
    """Result of :func:`analyze`: G(s), N(A), intersections, Nyquist and filtering verdicts."""

    G: LoopTransfer
    nonlinearity: Nonlinearity
    intersections: list[Intersection]
    open_loop_rhp_poles: int
    closed_loop_stable: bool  # Nyquist verdict for the linearized loop (N = 1)
    closed_loop_stable_eig: bool  # eigenvalues of the full Jacobian
    filtering: dict
    omega_grid: np.ndarray = field(repr=False)
    G_grid: np.ndarray = field(repr=False)

    @property
    def case(self) -> str:
        return self.G.case

    def to_dict(self) -> dict:
        """The ``lspump df --json`` contract (without ``parameter_set`` and ``jacobian``)."""
        return {
            "case": self.case,
            "saturated_state": self.G.state,
            "routed_entries": [f"df{r[1:]}/d{self.G.state}" for r in self.G.routed],
            "nonlinearity": self.nonlinearity.label,
            "G": {k: v for k, v in self.G.to_dict().items() if k in ("gain", "zeros", "poles")},
            "G_zpk": self.G.zpk_string(),
            "open_loop_rhp_poles": self.open_loop_rhp_poles,
            "closed_loop_stable": self.closed_loop_stable,
            "closed_loop_stable_eigenvalues": self.closed_loop_stable_eig,
            "intersections": [i.to_dict() for i in self.intersections],
            "filtering": self.filtering,
            # the frequency grid is rebuilt from G and its range (from_dict)
            "frequency_range": [float(self.omega_grid[0]), float(self.omega_grid[-1])],
            **saved_fields(self, skip=("omega_grid", "G_grid")),
        }

    @classmethod
    def from_dict(cls, d: dict) -> "DescribingFunctionAnalysis":
        """The analysis from its :meth:`to_dict` document: the saved fields, and the frequency
        grid rebuilt from G over ``frequency_range`` (as :func:`analyze` made it)."""
        from .loop import frequency_grid

        probe = from_saved_fields(cls, d, omega_grid=np.empty(0), G_grid=np.empty(0))
        w_min, w_max = (float(v) for v in d["frequency_range"])
        w = frequency_grid(probe.G, w_min, w_max)
        probe.omega_grid, probe.G_grid = w, probe.G.freqresp(w)
        return probe

    def summary(self) -> str:
        lines = [
            f"{self.case} saturation ({self.G.state}); G(s) = {self.G.zpk_string()}",
            f"  open-loop RHP poles: {self.open_loop_rhp_poles}; closed loop (Nyquist) "
            f"stable: {self.closed_loop_stable}; eigenvalues agree: "
            f"{self.closed_loop_stable == self.closed_loop_stable_eig}",
            f"  nonlinearity: {self.nonlinearity.label}",
        ]
        if not self.intersections:
            lines.append("  no intersection: no limit cycle predicted")
        for i in self.intersections:
            lines.append(
                f"  intersection: ω = {i.omega:.4g} rad/s ({i.frequency_hz:.4g} Hz), "
                f"A = {i.amplitude:.4g}, N = {i.N:.4g}, "
                f"{'stable' if i.stable else 'unstable'} limit cycle"
            )
        f = self.filtering
        lines.append(
            f"  filtering hypothesis {'holds' if f['holds'] else 'VIOLATED'}: "
            + ", ".join(
                f"{k} = {v:.3g}" for k, v in f.items() if isinstance(v, float) and k != "omega_star"
            )
        )
        return "\n".join(lines)

    def to_frame(self):
        """One row per intersection (empty when none)."""
        import pandas as pd

        cols = [
            "omega",
            "frequency_hz",
            "amplitude",
            "N",
            "stable",
            "stable_nyquist",
            "encirclements",
        ]
        return pd.DataFrame([i.to_dict() for i in self.intersections], columns=cols)

    def plot(self) -> dict:
        """``{"nyquist", "bode", "describing_function"}`` figures."""
        return {
            "nyquist": self.plot_nyquist(),
            "bode": self.plot_bode(),
            "describing_function": self.plot_N(),
        }

    def plot_nyquist(self, ax=None):
        """The thesis's picture (Figs. 42-44, 47, 50): −G(jω) and −1/N(A).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            The axes to draw on; default a new figure.
        """
        from ..plotting.stability import plot_nyquist

        return plot_nyquist(self, ax)

    def plot_bode(self):
        """Bode diagram of G(s) (Figs. 53-54) with ω* and its harmonics marked."""
        from ..plotting.stability import plot_bode

        return plot_bode(self)

    def plot_N(self):
        """N(A) against A (Figs. 39-40)."""
        from ..plotting.stability import plot_describing_function

        return plot_describing_function(self)


# ---------------------------------------------------------------------- numerics
def winding_number(point: complex, Gw: np.ndarray) -> int:
    """Counter-clockwise encirclements of ``point`` by G(jω), ω from −∞ to ∞, from the values
    ``Gw`` of G on an increasing grid of ω > 0 that resolves every resonance.

    Parameters
    ----------
    point : complex
        The point encircled.
    Gw : ndarray
        G(jω) on an increasing grid of ω > 0 that resolves every resonance.
    """
    d = Gw - point
    ph = np.unwrap(np.angle(d))
    total = 2 * (ph[-1] - ph[0])  # conjugate symmetry: (−∞, 0) mirrors (0, ∞)
    # closing contributions: G(±j∞) = 0 is a single point; G(0) is real, so no gaps
    return int(round(total / (2 * np.pi)))


def nyquist_closed_loop_stable(G: LoopTransfer, gain: float, Gw: np.ndarray) -> bool:
    """Positive loop with gain: closed-loop poles solve 1 − gain·G = 0; Z = P − N_ccw(1/gain).

    Parameters
    ----------
    G : LoopTransfer
        The loop.
    gain : float
        The loop gain [-], > 0.
    Gw : ndarray
        G(jω) on an increasing grid of ω > 0 that resolves every resonance.
    """
    P = G.open_loop_rhp_poles
    Nccw = winding_number(1.0 / gain, Gw)
    return (P - Nccw) == 0


def filtering_metrics(
    G: LoopTransfer,
    omega_star: float | None,
    *,
    harmonic_limit: float = 0.2,
    peak_limit: float = 0.1,
) -> dict:
    """The filtering hypothesis (Ch. 6.2) as numbers.

    Resonances are the lightly damped pole pairs of G (damping ratio < 0.3); their peak is
    |G| at the pair's frequency. With a predicted ω*: ``harmonic_3``, ``harmonic_5`` =
    |G(j k ω*)| / |G(j ω*)|, ``peak_ratio`` = largest resonance above ω* over |G(j ω*)|; the
    hypothesis holds when both harmonics are below ``harmonic_limit`` and the peak ratio below
    ``peak_limit``. Without a prediction only ``peak_to_dc`` (largest resonance over the
    low-frequency gain |G(j0)|, the thesis's own check of Figs. 53-54) decides. The default
    limits: harmonics attenuated by 14 dB, resonances 20 dB below the reference gain. (On the
    thesis's own Eqs. 30-31 this gives peak_to_dc = 0.29 for the PDFCV case, violated, and
    1.2e-4 for the actuator case, as Ch. 6.2 concludes.) ``G`` needs only ``poles`` and
    ``freqresp``.

    Parameters
    ----------
    G : LoopTransfer
        The loop (anything with ``poles`` and ``freqresp``).
    omega_star : float or None
        The predicted frequency [rad/s]; ``None`` without a prediction.
    harmonic_limit : float
        Largest |G(j k ω*)| / |G(j ω*)| of the 3rd and 5th harmonics for the hypothesis [-].
    peak_limit : float
        Largest resonance peak relative to the reference gain for the hypothesis [-].
    """
    g0 = abs(G.freqresp(np.array([0.0]))[0])
    res = [abs(p.imag) for p in G.poles if p.imag > 0 and -p.real / abs(p) < 0.3]
    lo = omega_star * 1.5 if omega_star else 0.0
    cand = [(abs(G.freqresp(np.array([w]))[0]), w) for w in res if w > lo]
    peak, w_peak = max(cand, default=(0.0, None))
    out: dict = {
        "omega_star": omega_star,
        "harmonic_3": None,
        "harmonic_5": None,
        "peak_ratio": None,
        "peak_omega": w_peak,
        "peak_to_dc": float(peak / g0) if g0 > 0 else math.inf,
    }
    if omega_star:
        gs = abs(G.freqresp(np.array([omega_star]))[0])
        out["harmonic_3"] = float(abs(G.freqresp(np.array([3 * omega_star]))[0]) / gs)
        out["harmonic_5"] = float(abs(G.freqresp(np.array([5 * omega_star]))[0]) / gs)
        out["peak_ratio"] = float(peak / gs)
        out["holds"] = bool(
            out["harmonic_3"] < harmonic_limit
            and out["harmonic_5"] < harmonic_limit
            and out["peak_ratio"] < peak_limit
        )
    else:
        out["holds"] = bool(out["peak_to_dc"] < peak_limit)
    return out


def _loeb_stable(G: LoopTransfer, nl, A: float, omega: float) -> bool:
    """Loeb: with a slightly larger amplitude the mode near jω must decay (Re < 0)."""
    lam_hi = G.closed_loop_poles(float(nl.N(A * 1.02)))
    lam_lo = G.closed_loop_poles(float(nl.N(A * 0.98)))
    near_hi = lam_hi[np.argmin(np.abs(lam_hi - 1j * omega))]
    near_lo = lam_lo[np.argmin(np.abs(lam_lo - 1j * omega))]
    return bool(
        near_hi.real < 0 and near_lo.real > 0 or near_hi.real < near_lo.real and near_hi.real < 0
    )


def analyze(
    G: LoopTransfer, nonlinearity, *, w_min: float = 1e-2, w_max: float = 1e6
) -> DescribingFunctionAnalysis:
    """Describing-function analysis of the positive loop G(s) with ``nonlinearity``.

    Returns every intersection of G(jω) with 1/N(A) (possibly none), the predicted amplitude
    [units of the saturated quantity] and frequency, and the limit cycle's stability.

    Parameters
    ----------
    G : LoopTransfer
        The positive loop broken at the saturated quantity (:func:`~lspump.stability.loop.loop_transfer`).
    nonlinearity : Saturation, DeadZone or StaticNonlinearity
        The static nonlinearity in the loop, in the units of the saturated quantity
        (:func:`saturation_for` gives the physical one of ``G``).
    w_min, w_max : float
        Frequency range searched for intersections [rad/s], 0 < ``w_min`` < ``w_max``.
    """
    if not all(hasattr(G, a) for a in ("freqresp", "poles", "zeros", "closed_loop_poles")):
        raise LspumpTypeError(
            f"analyze: G must be a LoopTransfer (lspump.loop_transfer(op, "
            f"case)), got {type(G).__name__}"
        )
    if not (hasattr(nonlinearity, "N") and hasattr(nonlinearity, "a_min")):
        raise LspumpTypeError(
            f"analyze: nonlinearity must be a Saturation, DeadZone or "
            f"StaticNonlinearity, got {type(nonlinearity).__name__}"
        )
    w_min = positive(w_min, "w_min", unit="rad/s")
    w_max = real(w_max, "w_max", lo=w_min, lo_open=True, unit="rad/s")
    w = frequency_grid(G, w_min, w_max)
    Gw = G.freqresp(w)
    im = Gw.imag
    out: list[Intersection] = []
    a0 = nonlinearity.a_min if nonlinearity.a_min > 0 else 1.0
    A_grid = np.geomspace(a0 * 1e-3, a0 * 1e6, 600)
    N_grid = np.asarray(nonlinearity.N(A_grid), dtype=float)
    for i in np.nonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)[0]:
        wi = brentq(
            lambda x: G.freqresp(np.array([x]))[0].imag, w[i], w[i + 1], xtol=1e-12, rtol=1e-12
        )
        g = G.freqresp(np.array([wi]))[0].real
        if g <= 0:
            continue
        n_star = 1.0 / g
        # every amplitude with N(A) = n_star (N may rise, fall, or do both)
        d = N_grid - n_star
        for j in np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]:
            A = brentq(
                lambda a, n=n_star: float(nonlinearity.N(a)) - n,
                A_grid[j],
                A_grid[j + 1],
                xtol=1e-15,
                rtol=1e-12,
            )
            stable = _loeb_stable(G, nonlinearity, A, wi)
            P = G.open_loop_rhp_poles
            n_hi = winding_number(1.0 / float(nonlinearity.N(A * 1.02)), Gw)
            n_lo = winding_number(1.0 / float(nonlinearity.N(A * 0.98)), Gw)
            # Slotine & Li's rule with P open-loop RHP poles: the quasi-linear loop must be
            # stable just above the amplitude (Z = P - N_ccw = 0) and unstable just below
            stable_nyq = (P - n_hi) == 0 and (P - n_lo) != 0
            out.append(Intersection(float(wi), float(A), float(n_star), stable, stable_nyq, n_hi))
    # the linearized loop itself (N = 1): the model's Jacobian for the physical cases
    cl = nyquist_closed_loop_stable(G, 1.0, Gw)
    eig_stable = bool(np.all(np.linalg.eigvals(G.A + G.B @ G.C).real < 0))
    stable_lc = [i for i in out if i.stable]
    star = max(stable_lc, key=lambda i: i.amplitude).omega if stable_lc else None
    filt = filtering_metrics(G, star)
    return DescribingFunctionAnalysis(
        G, nonlinearity, out, G.open_loop_rhp_poles, cl, eig_stable, filt, w, Gw
    )


def saturation_for(G: LoopTransfer, *, form: str = "biased") -> Saturation:
    """The saturation of G's quantity from the physical limits around the operating point.

    Actuator: stops at 0 and y_max around x6o. Spool: travel x_null ± spool_travel around x4o.
    ``form="symmetric"`` uses Eq. 29 with the range to the nearer limit.

    Parameters
    ----------
    G : LoopTransfer
        The loop whose saturated quantity (``G.case``: actuator x6 or spool x4) is limited.
    form : {"biased", "symmetric"}
        ``"biased"``: the true limits around the operating point (asymmetric);
        ``"symmetric"``: Eq. 29 with the linear range to the nearer limit.
    """
    if not isinstance(G, LoopTransfer) or G.op is None:
        raise LspumpTypeError(
            f"saturation_for: G must be a LoopTransfer of an operating point, "
            f"got {type(G).__name__}"
        )
    p = G.op.params
    x = G.op.as_dict()[G.state]
    if G.case == "actuator":  # the actuator's stops 0 .. y_max (x6)
        lo, hi = 0.0 - x, p.y_max - x
    else:
        lo, hi = p.x4_min - x, p.x4_max - x
    if not lo < 0 < hi:
        side = "lower" if lo >= 0 else "upper"
        raise LspumpError(
            f"the {G.case} case has no linear range: at the operating point {G.state} = "
            f"{x:.6g} m rests on its {side} stop (limits {x + lo:.6g} .. {x + hi:.6g} m), i.e. "
            "it is saturated at equilibrium; no describing-function analysis for this case"
        )
    if form == "symmetric":
        return Saturation.centered(min(hi, -lo)) if lo < 0 < hi else Saturation(lo, hi)
    choice(form, "form", ("biased", "symmetric"))
    return Saturation(lo, hi)
