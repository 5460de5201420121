"""A synthetic test-bed benchmark (no measured data ships with the thesis): a documented "true"
variant of ``table2`` simulated on a Ch. 4.1 dynamic profile, plus noise, clearly flagged
synthetic in its sidecar."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import LspumpError
from ..io import Outputs, check_output_path, dumps_toml, text_writer
from ..model.parameters import Parameters
from ..model.sets import load
from ..solve.solver import Solver
from ..units import M3S_PER_LPM, from_si
from .data import TestData
from .profiles import make_test_inputs
from .simulation import simulate_test

__all__ = [
    "SYNTHETIC_TRUE",
    "SYNTHETIC_NOISE",
    "SYNTHETIC_FLOW_NOISE",
    "synthetic_true_params",
    "make_synthetic",
    "synthetic_path",
    "round_sig",
    "write_synthetic",
]


#: the "true" variant of table2 behind the synthetic data (the droop knee and width keep their
#: defaults, 13 MPa and 0.5 MPa, and are listed in the sidecar's [true] table)
SYNTHETIC_TRUE = {"beta": 2.0e9, "V_pd": 0.008, "V_c": 0.0004, "ls_droop": 0.07}
_TRUE_KEYS = (
    "beta",
    "V_pd",
    "V_c",
    "ls_droop",
    "ls_droop_knee",
    "ls_droop_width",
    "margin",
    "omega_p",
    "A_o",
)
SYNTHETIC_NOISE = 45e3  # Pa rms, Table 3's RMSE floor is ~40-50 kPa
SYNTHETIC_FLOW_NOISE = 0.2 * M3S_PER_LPM  # m^3/s rms (0.2 L/min)


def synthetic_true_params(base: Parameters | None = None) -> Parameters:
    """The documented "true" variant of ``table2`` used to generate the synthetic data.

    Parameters
    ----------
    base : Parameters, optional
        The set the variant is made from; default ``table2``.
    """
    base = base or load("table2")
    return base.replace(**SYNTHETIC_TRUE)


def make_synthetic(
    *,
    kind: str = "dynamic",
    speed="500 rpm",
    flow="20 L/min",
    duration: float = 60.0,
    noise: float = SYNTHETIC_NOISE,
    flow_noise: float = SYNTHETIC_FLOW_NOISE,
    seed: int = 20240,
    digits: int = 4,
    params: Parameters | None = None,
) -> TestData:
    """Synthetic run (clearly labelled ``synthetic`` in ``meta``) from the "true" variant of
    ``table2`` (:data:`SYNTHETIC_TRUE`, margin droop ``ls_droop`` included), with Gaussian
    noise of ``noise`` Pa on both pressures and ``flow_noise`` m³/s on the flow, rounded to
    ``digits`` significant digits (as stored).

    Reproducible: same arguments -> same arrays (fixed seed).

    Parameters
    ----------
    kind : {"dynamic", "quasi-steady"}
        The Ch. 4.1 load profile: steps of load pressure, or a slow ramp up and down.
    speed : float or str
        Pump speed: a number [rpm] or a string with a unit.
    flow : float or str
        Flow the FCV area is set for: a number [m³/s] or a string with a unit
        (``"20 L/min"``).
    duration : float
        Length of the run [s], > 0.
    noise : float
        Standard deviation of the Gaussian noise on both pressures [Pa], >= 0.
    flow_noise : float
        Standard deviation of the Gaussian noise on the flow [m³/s], >= 0.
    seed : int
        Seed of the noise, >= 0.
    digits : int
        Significant digits the values are rounded to, >= 1 (0: not rounded).
    params : Parameters, optional
        The "true" model; default :data:`SYNTHETIC_TRUE`.
    """
    p_true = params or synthetic_true_params()
    inp = make_test_inputs(
        p_true.replace(margin=2.9e6), kind=kind, speed=speed, flow=flow, duration=duration
    )
    clean = TestData(inp.t, inp.p_load, inp.p_load, None, inp.speed, inp.fcv_area, "synthetic")
    sim = simulate_test(p_true, clean, input_filter_hz=None, solver=Solver(rtol=1e-7, atol=1e-7))
    rng = np.random.default_rng(seed)
    n = inp.t.size
    pl = inp.p_load + rng.normal(0, noise, n)
    pd_ = sim.discharge_pressure + rng.normal(0, noise, n)
    q = sim.flow + rng.normal(0, flow_noise, n)

    def rnd(x):
        return round_sig(x, digits) if digits else x

    q_lpm = rnd(from_si(q, "L/min"))
    true = {k: float(getattr(p_true, k)) for k in _TRUE_KEYS}
    true["A_o"] = float(inp.fcv_area)
    true["omega_p"] = float(inp.speed)
    meta = {
        "synthetic": True,
        "kind": kind,
        "seed": seed,
        "noise_pa": noise,
        "flow_noise_m3s": flow_noise,
        "base": "table2",
        "true": true,
    }
    return TestData(
        np.round(inp.t, 6),
        rnd(pl),
        rnd(pd_),
        q_lpm * M3S_PER_LPM,
        inp.speed,
        inp.fcv_area,
        "synthetic",
        meta,
    )


def synthetic_path(name: str = "synthetic_dynamic_500rpm_20lpm") -> Path:
    """Path of a shipped synthetic benchmark file (CSV).

    Parameters
    ----------
    name : str
        The file's stem (``"synthetic_dynamic_500rpm_20lpm"``, ...; an unknown name is an
        error listing the shipped ones).
    """
    from importlib import resources

    p = Path(str(resources.files("lspump.testbed") / "data" / f"{name}.csv"))
    if not p.is_file():
        raise LspumpError(f"no shipped synthetic data set {name!r}")
    return p


def round_sig(x, digits: int) -> np.ndarray:
    """``x`` rounded to ``digits`` significant digits (vectorised).

    Parameters
    ----------
    x : array_like
        Values.
    digits : int
        Significant digits, >= 1.
    """
    x = np.asarray(x, float)
    with np.errstate(divide="ignore"):
        e = np.floor(np.log10(np.abs(np.where(x == 0, 1.0, x))))
    f = 10.0 ** (digits - 1 - e)
    return np.round(x * f) / f


def write_synthetic(
    path: str | os.PathLike, data: TestData, *, digits: int = 4, description: str = ""
) -> Path:
    """Write a synthetic run as a compact CSV (MPa, L/min, ``digits`` significant digits) and
    its sidecar TOML (``synthetic = true``, the true values, the noise levels).

    Parameters
    ----------
    path : str or path-like
        The CSV file (the sidecar is ``path`` with ``.toml``).
    data : TestData
        The synthetic run.
    digits : int
        Significant digits of the values, >= 1.
    description : str
        Text of the sidecar's ``description``.
    """
    path = check_output_path(path, (".csv",), "synthetic data file")
    m = dict(data.meta)
    import pandas as pd

    cols = {
        "time [s]": np.char.mod("%.7g", data.t),
        "load_pressure [MPa]": from_si(data.load_pressure, "MPa"),
        "discharge_pressure [MPa]": from_si(data.discharge_pressure, "MPa"),
    }
    if data.flow is not None:
        cols["flow [L/min]"] = from_si(data.flow, "L/min")
    df = pd.DataFrame(cols)
    header = (
        "# SYNTHETIC test-bed run generated by lspump.testbed.synthetic.make_synthetic "
        "(not a measurement); see the .toml sidecar\n"
    )

    def write(tmp: str) -> None:
        with open(tmp, "w") as fh:
            fh.write(header)
            df.to_csv(fh, index=False, float_format=f"%.{digits}g")

    side: dict[str, Any] = {
        "synthetic": True,
        "description": description
        or "SYNTHETIC data generated by "
        "lspump.testbed.synthetic.make_synthetic from a 'true' variant of table2 (the [true] table: "
        "parameter keys and values, SI); not a measurement",
        "speed": f"{from_si(data.speed, 'rpm'):.6g} rpm",
        "fcv_area": f"{data.fcv_area!r} m^2",
        "kind": m.get("kind", ""),
        "seed": int(m.get("seed", 0)),
        "duration": f"{data.duration:g} s",
        "noise": f"{m.get('noise_pa', 0):g} Pa",
        "flow_noise": f"{m.get('flow_noise_m3s', 0):g} m^3/s",
        "base": m.get("base", "table2"),
    }
    side["true"] = {k: float(v) for k, v in m.get("true", {}).items()}
    out = Outputs()
    out.add(path, write)
    out.add(path.with_suffix(".toml"), text_writer(dumps_toml(side)))
    out.commit()
    return path
