"""Test inputs of Ch. 4.1: the FCV area for a flow, dynamic (steps) and quasi-steady (ramp)
load-pressure profiles, and the inputs of one test (250-1000 rpm, 5-100 L/min)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import LspumpError
from ..model.parameters import Parameters
from ..units import parse_quantity
from .data import SAMPLE_RATE, parse_speed

__all__ = [
    "fcv_area_for_flow",
    "dynamic_load_profile",
    "quasi_steady_load_profile",
    "make_test_inputs",
]


def fcv_area_for_flow(params: Parameters, flow: float | str) -> float:
    """FCV area that passes ``flow`` at the set's margin: A_o = Q / (C_d sqrt(2 margin / ρ))."""
    if isinstance(flow, str):
        q = parse_quantity(flow, "m^3/s", what="flow")
    elif isinstance(flow, bool) or not isinstance(flow, (int, float)):
        raise LspumpError(
            f"flow must be a number of m^3/s or a text such as '20 L/min', got {flow!r}"
        )
    else:
        q = float(flow)
    if not (math.isfinite(q) and q > 0):
        raise LspumpError(f"flow must be > 0 m^3/s, got {flow!r}")
    return q / (params.C_d * math.sqrt(2 * params.margin / params.rho))


def dynamic_load_profile(
    *,
    duration: float = 60.0,
    step: float = 2.0,
    p_low: float = 2e6,
    p_high: float = 20e6,
    rise: float = 0.05,
    rate: float = SAMPLE_RATE,
) -> tuple[np.ndarray, np.ndarray]:
    """Load-pressure steps every ``step`` s, up from ``p_low`` to ``p_high`` in the first half
    and down again in the second (Ch. 4.1 dynamic testing); each step ramps over ``rise`` s
    (a load valve is not instantaneous)."""
    for v, what in ((duration, "duration"), (step, "step"), (rise, "rise"), (rate, "rate")):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise LspumpError(f"load profile: {what} must be a positive number, got {v!r}")
    n_sets = int(round(duration / step))
    if n_sets < 2:
        raise LspumpError("duration must hold at least two steps")
    half = (n_sets + 1) // 2
    up = np.linspace(p_low, p_high, half)
    down = np.linspace(p_high, p_low, n_sets - half + 1)[1:] if n_sets - half else np.array([])
    levels = np.r_[up, down]
    t = np.arange(int(round(duration * rate)) + 1) / rate
    k = np.minimum((t // step).astype(int), n_sets - 1)
    prev = np.r_[levels[0], levels[:-1]][k]
    frac = np.clip((t - k * step) / rise, 0, 1)
    frac = 0.5 - 0.5 * np.cos(np.pi * frac)
    return t, prev + (levels[k] - prev) * frac


def quasi_steady_load_profile(
    *, duration: float = 60.0, p_low: float = 2e6, p_high: float = 20e6, rate: float = SAMPLE_RATE
) -> tuple[np.ndarray, np.ndarray]:
    """A slow ramp up then down (Ch. 4.1 quasi-steady testing)."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    tri = 1 - np.abs(2 * t / duration - 1)
    return t, p_low + (p_high - p_low) * tri


def make_test_inputs(
    params: Parameters,
    *,
    kind: str = "dynamic",
    speed="500 rpm",
    flow="20 L/min",
    duration: float = 60.0,
    **profile_kw,
) -> dict:
    """Inputs of one Ch. 4.1 test: ``{"t", "p_load", "speed" [rad/s], "fcv_area" [m²]}``."""
    sp = parse_speed(speed)
    area = fcv_area_for_flow(params, flow)
    if kind == "dynamic":
        t, p = dynamic_load_profile(duration=duration, **profile_kw)
    elif kind in ("quasi-steady", "quasi_steady", "quasisteady"):
        t, p = quasi_steady_load_profile(duration=duration, **profile_kw)
    else:
        raise LspumpError(f"test kind {kind!r}: use 'dynamic' or 'quasi-steady'")
    return {"t": t, "p_load": p, "speed": sp, "fcv_area": area}
