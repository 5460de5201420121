"""Hopf points: location, and criticality by the first Lyapunov coefficient.

At a Hopf point of an equilibrium branch a complex pair λ = ±iω₀ of the Jacobian crosses the
imaginary axis and a branch of periodic orbits is born. Whether it bifurcates *supercritically*
(a small stable cycle on the side where the equilibrium is unstable: soft onset of hunting) or
*subcritically* (an unstable cycle on the stable side: hard onset, a threshold, coexisting
attractors beyond it) is decided by the sign of the first Lyapunov coefficient (Kuznetsov,
Elements of Applied Bifurcation Theory, 3rd ed., Eq. 3.20):

    l1 = 1/(2ω₀) Re[ ⟨p, C(q,q,q̄)⟩ − 2⟨p, B(q, A⁻¹B(q,q̄))⟩ + ⟨p, B(q̄, (2iω₀I − A)⁻¹B(q,q))⟩ ]

with A q = iω₀ q, Aᵀ p = −iω₀ p, ⟨q, q⟩ = 1, ⟨p, q⟩ = p̄ᵀq = 1, and B, C the second and third
derivatives of the vector field as multilinear forms. Its magnitude depends on that normalisation
(it is computed on the scaled states z = x / STATE_SCALE); its sign does not. They are exact here: directional derivatives of the CasADi
expression (``jtimes`` of ``jtimes``), evaluated on the scaled states. l1 < 0: supercritical;
l1 > 0: subcritical. (The planar system ż = (μ + iω)z + c₁ z|z|², z = x₁ + i x₂, gives
l1 = 2 Re c₁ / ω with this normalisation; tested.)

The piecewise terms of the pump (stops, valve branch) are smooth in a neighbourhood of a Hopf
point in the interior of a branch; a Hopf point *on* a switching surface has no Lyapunov
coefficient in this sense and is reported so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .system import OdeSystem

__all__ = ["HopfPoint", "lyapunov_coefficient", "critical_pair"]


@dataclass(frozen=True)
class HopfPoint:
    """A located Hopf point."""

    value: float  # parameter value [its unit]
    state: np.ndarray  # equilibrium [SI]
    omega: float  # ω₀ [rad/s]
    l1: float | None  # first Lyapunov coefficient (scaled states; the sign is what matters)
    residual: float  # |Re λ| / ω₀ at the located point

    @property
    def frequency_hz(self) -> float:
        return self.omega / (2 * math.pi)

    @property
    def criticality(self) -> str:
        if self.l1 is None or not math.isfinite(self.l1):
            return "undetermined"
        return "supercritical" if self.l1 < 0 else "subcritical"


def critical_pair(A: np.ndarray) -> tuple[complex, np.ndarray, np.ndarray]:
    """The eigenvalue of the pair closest to the imaginary axis (Im > 0), its right eigenvector
    q and the adjoint p (Aᵀp = λ̄ p... normalised ⟨p, q⟩ = p̄ᵀ q = 1).

    Parameters
    ----------
    A : ndarray
        A square real matrix (a Jacobian) [1/s].
    """
    ev, V = np.linalg.eig(A)
    cand = [i for i in range(ev.size) if ev[i].imag > 1e-9 * max(1.0, abs(ev[i]))]
    if not cand:
        raise ValueError("no complex eigenvalue pair")
    k = min(cand, key=lambda i: abs(ev[i].real))
    lam = ev[k]
    q = V[:, k]
    q = q / np.linalg.norm(q)
    evT, W = np.linalg.eig(A.T)
    j = int(np.argmin(np.abs(evT - np.conj(lam))))
    p = W[:, j]
    p = p / np.conj(np.vdot(p, q))  # now vdot(p, q) = p̄ᵀ q = 1
    return lam, q, p


@lru_cache(maxsize=16)
def _forms(system: OdeSystem):
    """CasADi functions of the scaled field g(z) = f(S z)/S: Jacobian, B(u, v), C(u, v, w)."""
    import casadi as ca

    n = system.n
    S = ca.DM(system.scale)
    z = ca.SX.sym("z", n)
    g = ca.substitute(system.f, system.x, z * S) / S
    u, v, w = ca.SX.sym("u", n), ca.SX.sym("v", n), ca.SX.sym("w", n)
    gu = ca.jtimes(g, z, u)
    guv = ca.jtimes(gu, z, v)
    guvw = ca.jtimes(guv, z, w)
    c = system.c
    return (
        ca.Function("J", [z, c], [ca.jacobian(g, z)]),
        ca.Function("B", [z, c, u, v], [guv]),
        ca.Function("C", [z, c, u, v, w], [guvw]),
    )


def _bilinear(Bf, z, c, x, y):
    r = lambda a, b: np.asarray(Bf(z, c, a, b)).ravel()  # noqa: E731
    return (r(x.real, y.real) - r(x.imag, y.imag)) + 1j * (r(x.real, y.imag) + r(x.imag, y.real))


def _trilinear(Cf, z, c, x, y, w):
    def r(a, b, d):
        return np.asarray(Cf(z, c, a, b, d)).ravel()

    parts = 0j
    for sx, ax in ((1, x.real), (1j, x.imag)):
        for sy, ay in ((1, y.real), (1j, y.imag)):
            for sw, aw in ((1, w.real), (1j, w.imag)):
                parts = parts + sx * sy * sw * r(ax, ay, aw)
    return parts


def lyapunov_coefficient(
    system: OdeSystem, x: np.ndarray, c: np.ndarray | None = None
) -> tuple[float, float]:
    """``(l1, ω₀)`` at the equilibrium ``x`` [SI] of ``system`` with constants ``c``, computed
    on the scaled states (module docstring). Meaningful at a Hopf point (Re λ = 0).

    Parameters
    ----------
    system : OdeSystem
        The system.
    x : ndarray
        An equilibrium [SI] (at a Hopf point).
    c : ndarray, optional
        Constants vector; default ``system.constants``.
    """
    Jf, Bf, Cf = _forms(system)
    c = system.constants if c is None else np.asarray(c, float)
    z = np.asarray(x, float) / system.scale
    A = np.asarray(Jf(z, c))
    lam, q, p = critical_pair(A)
    w0 = float(lam.imag)
    Bqq = _bilinear(Bf, z, c, q, q)
    Bqqb = _bilinear(Bf, z, c, q, np.conj(q))
    Cqqqb = _trilinear(Cf, z, c, q, q, np.conj(q))
    n = A.shape[0]
    h11 = np.linalg.solve(A, Bqqb)
    h20 = np.linalg.solve(2j * w0 * np.eye(n) - A, Bqq)
    val = (
        np.vdot(p, Cqqqb)
        - 2 * np.vdot(p, _bilinear(Bf, z, c, q, h11))
        + np.vdot(p, _bilinear(Bf, z, c, np.conj(q), h20))
    )
    return float(val.real / (2 * w0)), w0
