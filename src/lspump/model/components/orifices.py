"""Shared equation primitives of the components: the math back ends (plain floats, NumPy,
CasADi), the regularised sharp-edged orifice law (Eq. 2 with reconciliation R10), the
laminar-turbulent transition (lspump extension), penalty end stops and the pressure floor.

Every component writes its equations once against a back end ``ops`` (``sqrt``, ``atan``,
``where``, ``fmax``, ``fmin``, ``log1p``, ``exp``, ``fabs``), so that the same text is evaluated
with floats (reference path), NumPy arrays (outputs along a trajectory) and CasADi symbols
(compiled right-hand side, exact Jacobian by algorithmic differentiation).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

__all__ = [
    "FLOAT",
    "NUMPY",
    "casadi_ops",
    "orifice_flow",
    "stop_force",
    "floored",
    "smooth_max",
    "TRANSITION_HALF_WIDTH",
]


def _py_where(c, a, b):
    return a if c else b


FLOAT = SimpleNamespace(
    sqrt=math.sqrt,
    atan=math.atan,
    where=_py_where,
    fmax=max,
    fmin=min,
    log1p=math.log1p,
    exp=math.exp,
    fabs=abs,
)
NUMPY = SimpleNamespace(
    sqrt=np.sqrt,
    atan=np.arctan,
    where=np.where,
    fmax=np.maximum,
    fmin=np.minimum,
    log1p=np.log1p,
    exp=np.exp,
    fabs=np.abs,
)


def _casadi_ops():
    import casadi as ca

    return SimpleNamespace(
        sqrt=ca.sqrt,
        atan=ca.atan,
        where=ca.if_else,
        fmax=ca.fmax,
        fmin=ca.fmin,
        log1p=ca.log1p,
        exp=ca.exp,
        fabs=ca.fabs,
    )


def casadi_ops():
    """The CasADi math back end of :func:`equations` (for symbolic constants and terms)."""
    return _casadi_ops()


def _orifice(dp, c, ops):
    """Regularised sqrt(2/ρ)·sign(Δp)·sqrt|Δp| (Eq. 2), laminar for |Δp| << Δp_l [√(m³/kg)·√Pa]."""
    return c.s2r * dp / ops.sqrt(ops.sqrt(dp * dp + c.dp_lam * c.dp_lam))


#: Half-width δ of the laminar-turbulent blend in z = Re_t/Re_cr (lspump extension): laminar
#: for z <= 1 − δ, turbulent for z >= 1 + δ, a quadratic fillet between.
TRANSITION_HALF_WIDTH = 0.5
_TINY_DP = 1e-12  # [Pa] keeps sqrt|Δp| finite (value and derivative) in branches not taken


def _phi_band(dp, c, ops):
    """Fixed-band orifice law (Eq. 2 regularised, reconciliation R10) as ``(φ, ∂φ/∂Δp, ∂φ/∂D_h)``:
    φ = Δp (Δp² + Δp_l²)^(-1/4) [√Pa], ∂φ/∂Δp = (Δp²/2 + Δp_l²)(Δp² + Δp_l²)^(-5/4) [1/√Pa],
    ∂φ/∂D_h = 0; the flow is C_d A sqrt(2/ρ) φ [m³/s]."""
    r = dp * dp + c.dp_lam * c.dp_lam
    q = ops.sqrt(ops.sqrt(r))
    return dp / q, (0.5 * dp * dp + c.dp_lam * c.dp_lam) / (r * q), 0.0 * dp


def _phi_reynolds(dp, dh, c, ops):
    """Orifice law with a laminar-turbulent transition from ``Re_critical`` and the hydraulic
    diameter ``dh`` [m] (lspump extension, as Simscape's orifice blocks), as
    ``(φ, ∂φ/∂Δp, ∂φ/∂D_h)``; the flow is C_d A sqrt(2/ρ) φ [m³/s].

    z = Re_t/Re_cr with Re_t = C_d D_h sqrt(2|Δp|/ρ)/ν the Reynolds number of the turbulent law
    (so z = κ sqrt|Δp|, κ = C_d D_h sqrt(2/ρ)/(ν Re_cr) [1/√Pa]); φ = sign(Δp) sqrt|Δp| h(z) with

    * h = z for z <= 1 − δ: laminar, φ = κ Δp, i.e. flow = 2 C_d² A D_h Δp / (ρ ν Re_cr), the
      laminar orifice flow of Simscape's hydraulic orifice (equal to Eq. 2 at Re_t = Re_cr);
    * h = 1 for z >= 1 + δ: turbulent, Eq. 2 exactly;
    * h = z − (z − 1 + δ)²/(4δ) between: value and slope continuous at both ends (C¹, monotone).

    Every branch stays finite (value and derivatives) for all Δp and D_h >= 0, so the exact
    Jacobian of the selected branch is never polluted by an untaken one.
    """
    re = ops.where(c.Re_critical > 0.0, c.Re_critical, 1.0)
    kp = c.C_d * c.s2r / (c.nu * re)  # ∂z/∂(D_h sqrt|Δp|) [1/(m √Pa)]
    kappa = kp * dh
    s = ops.sqrt(ops.fmax(ops.fabs(dp), _TINY_DP))
    z = kappa * s
    d = TRANSITION_HALF_WIDTH
    za = 1.0 - d
    sg = dp / s  # sign(Δp) sqrt|Δp|
    h = z - (z - za) * (z - za) / (4.0 * d)
    hp = 1.0 - (z - za) / (2.0 * d)
    lam = (kappa * dp, kappa, kp * dp)
    tur = (sg, 0.5 / s, 0.0 * dp)
    tra = (sg * h, 0.5 * h / s + 0.5 * hp * kappa, kp * dp * hp)
    laminar, turbulent = z <= za, z >= 1.0 + d
    return tuple(
        ops.where(laminar, a, ops.where(turbulent, b, t)) for a, b, t in zip(lam, tur, tra)
    )


def _phi(dp, dh, c, ops):
    """``(φ [√Pa], ∂φ/∂Δp [1/√Pa], ∂φ/∂D_h [√Pa/m])`` of the active orifice law (Eq. 2 with
    the flow C_d A sqrt(2/ρ) φ): the Reynolds transition when ``Re_critical > 0`` (lspump
    extension), else the fixed band of reconciliation R10."""
    on = c.Re_critical > 0.0
    if isinstance(on, (bool, np.bool_)):
        return _phi_reynolds(dp, dh, c, ops) if on else _phi_band(dp, c, ops)
    rey, band = _phi_reynolds(dp, dh, c, ops), _phi_band(dp, c, ops)
    return tuple(ops.where(on, a, b) for a, b in zip(rey, band))


def stop_force(pos, vel, lo, hi, k, cdamp, ops):
    """Penalty end-stop force [N]: pushes back into [lo, hi], never pulls (inelastic-ish)."""
    below = ops.fmax(0.0, k * (lo - pos) - cdamp * vel)
    above = ops.fmax(0.0, k * (pos - hi) + cdamp * vel)
    return ops.where(pos < lo, below, 0.0) - ops.where(pos > hi, above, 0.0)


def floored(rate, pressure, c, ops):
    """dp/dt with the pressure floor (reconciliation R10): a falling pressure stops within
    ``band`` below P_tank [Pa/s]."""
    s = ops.fmin(1.0, ops.fmax(0.0, (pressure - (c.P_tank - c.band)) / c.band))
    return ops.where(rate < 0.0, rate * s, rate)


def orifice_flow(area, dp, c, ops):
    """Sharp-edged orifice flow C_d A sqrt(2/ρ) sign(Δp) sqrt|Δp| (Eq. 2), regularised as in
    reconciliation R10 (laminar within ``dp_laminar`` of 0) [m³/s].

    Parameters
    ----------
    area : value
        Opening area A [m²].
    dp : value
        Pressure difference upstream − downstream [Pa].
    c : namespace
        Legacy constants (``C_d``, ``s2r`` = sqrt(2/ρ), ``dp_lam``).
    ops : namespace
        Math back end.
    """
    return area * c.C_d * _orifice(dp, c, ops)


def smooth_max(a, b, width, ops):
    """``max(a, b)`` smoothed over ``width`` [same unit]: ``(a + b)/2 + sqrt(((a − b)/2)² + w²)``.
    It exceeds max(a, b) by ``w`` at a = b and by ``w²/|a − b|`` to first order for
    |a − b| >> w; C∞ with slope 1/2 to each side at a = b (the LS shuttle network,
    docs/components.md)."""
    h = 0.5 * (a - b)
    return 0.5 * (a + b) + ops.sqrt(h * h + width * width)
