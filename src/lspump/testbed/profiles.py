"""Test inputs of Ch. 4.1: the FCV area for a flow, dynamic (steps) and quasi-steady (ramp)
load-pressure profiles, and the inputs of one test (250-1000 rpm, 5-100 L/min)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._check import choice, positive
from ..errors import LspumpError
from ..model.parameters import Parameters
from ..units import parse_quantity
from .data import SAMPLE_RATE, parse_speed

__all__ = [
    "fcv_area_for_flow",
    "dynamic_load_profile",
    "quasi_steady_load_profile",
    "make_test_inputs",
    "TestInputs",
]


@dataclass(frozen=True, eq=False)
class TestInputs:
    """The inputs of one Ch. 4.1 test: time ``t`` [s], load pressure ``p_load`` [Pa] on it,
    pump ``speed`` [rad/s] and ``fcv_area`` [m²]."""

    t: np.ndarray
    p_load: np.ndarray
    speed: float
    fcv_area: float

    __test__ = False  # not a pytest class


def fcv_area_for_flow(params: Parameters, flow: float | str) -> float:
    """FCV area that passes ``flow`` at the set's margin: A_o = Q / (C_d sqrt(2 margin / ρ)).

    Parameters
    ----------
    params : Parameters
        The set (its margin pressure, C_d and ρ).
    flow : float or str
        The flow: a number [m³/s] or a string with a unit (``"20 L/min"``), > 0.
    """
    q = parse_quantity(flow, "m^3/s", what="flow") if isinstance(flow, str) else flow
    q = positive(q, "flow", unit="m^3/s (or a text such as '20 L/min')")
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
    (a load valve is not instantaneous).

    Parameters
    ----------
    duration : float
        Length [s], > 0.
    step : float
        Time between steps [s], > 0.
    p_low, p_high : float
        Lowest and highest load pressure [Pa], ``p_low < p_high``.
    rise : float
        Ramp time of each step [s], >= 0.
    rate : float
        Sampling rate [Hz], > 0.
    """
    duration = positive(duration, "duration", unit="s")
    step = positive(step, "step", unit="s")
    rise = positive(rise, "rise", unit="s")
    rate = positive(rate, "rate", unit="Hz")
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
    """A slow ramp up then down (Ch. 4.1 quasi-steady testing).

    Parameters
    ----------
    duration : float
        Length [s], > 0.
    p_low, p_high : float
        Lowest and highest load pressure [Pa], ``p_low < p_high``.
    rate : float
        Sampling rate [Hz], > 0.
    """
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
) -> TestInputs:
    """Inputs of one Ch. 4.1 test (:class:`TestInputs`: ``t`` [s], ``p_load`` [Pa],
    ``speed`` [rad/s], ``fcv_area`` [m²]).

    Parameters
    ----------
    params : Parameters
        A test-bed set (the FCV area for ``flow`` follows from it).
    kind : {"dynamic", "quasi-steady"}
        The Ch. 4.1 load profile: steps of load pressure, or a slow ramp up and down.
    speed : float or str
        Pump speed: a number [rpm] or a string with a unit.
    flow : float or str
        Flow the FCV area is set for: a number [m³/s] or a string with a unit
        (``"20 L/min"``).
    duration : float
        Length of the profile [s], > 0.
    **profile_kw
        Keywords of :func:`dynamic_load_profile` or :func:`quasi_steady_load_profile`
        (pressure levels [Pa], step length [s], rate [Hz]).
    """
    if kind in ("quasi_steady", "quasisteady"):
        kind = "quasi-steady"
    kind = choice(kind, "kind", ("dynamic", "quasi-steady"))
    sp = parse_speed(speed)
    area = fcv_area_for_flow(params, flow)
    if kind == "dynamic":
        t, p = dynamic_load_profile(duration=duration, **profile_kw)
    else:
        t, p = quasi_steady_load_profile(duration=duration, **profile_kw)
    return TestInputs(t, p, sp, area)
