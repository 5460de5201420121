"""Validation of the test-bed model against measured data (thesis Ch. 4.1, Eq. 25, Table 3).

The test-bed model (``load_model = "testbed"``) takes the measured load pressure as its input and
predicts the pump discharge pressure (and flow) on the data's time base. The comparison is the
thesis's: the run is cut into sets of 2 s (2001 points at 1 kHz), the RMSE of each set is
Eq. 25, the first half of the sets is the increasing part (I), the second half the decreasing
part (D), and Table 3 reports mean, max and min of the set RMSEs for I and D.

Extras beyond the thesis (documented in ``docs/validation.md``):

* the measured load pressure is low-pass filtered (zero phase, default 30 Hz) before it drives
  the model, because sensor noise on an input excites the 370 Hz PDFCV mode and makes the stiff
  integration very slow without changing the comparison;
* the margin droop of Ch. 4.1 is not handled here: it is part of the model (``Parameters``
  fields ``ls_droop``, ``ls_droop_knee``, ``ls_droop_width``; see ``lspump.model``) and is fitted
  like any other parameter by :mod:`lspump.calibration`;
* a synthetic benchmark run (:func:`make_synthetic`) since no measured data ship with the thesis.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import tomllib

from . import model
from .errors import LspumpError, NoEquilibriumError, SolverError
from .io import atomic_write
from .parameters import Parameters
from .signals import zero_phase_lowpass
from .units import canonical_unit, parse_quantity, to_si

SAMPLE_RATE = 1000.0  # Hz, the thesis's data rate (2001 points per 2 s set)
SET_POINTS = 2001
GAUGE_FLOOR = -1e5  # Pa: a gauge pressure below -1 bar is impossible

REQUIRED = {"time": "s", "load_pressure": "Pa", "discharge_pressure": "Pa"}
OPTIONAL = {"flow": "m^3/s"}
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_ ]*?)\s*(?:\[\s*([^\]]*)\s*\])?\s*$")


# ---------------------------------------------------------------------- data
@dataclass(frozen=True)
class TestData:
    """One test-bed run in SI: gauge pressures [Pa], flow [m³/s], speed [rad/s], area [m²]."""

    t: np.ndarray
    load_pressure: np.ndarray
    discharge_pressure: np.ndarray
    flow: np.ndarray | None
    speed: float | None
    fcv_area: float | None
    source: str = ""
    meta: dict = dataclasses.field(default_factory=dict, compare=False)

    __test__ = False  # not a pytest class

    @property
    def n(self) -> int:
        return int(self.t.size)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def slice(self, t0: float, t1: float) -> "TestData":
        """The samples with t0 <= t <= t1 (time kept as recorded)."""
        m = (self.t >= t0 - 1e-9) & (self.t <= t1 + 1e-9)
        if m.sum() < 2:
            raise LspumpError(f"{self.source}: window [{t0}, {t1}] s holds fewer than 2 samples")
        return dataclasses.replace(
            self, t=self.t[m], load_pressure=self.load_pressure[m],
            discharge_pressure=self.discharge_pressure[m],
            flow=None if self.flow is None else self.flow[m])

    def to_frame(self):
        import pandas as pd

        cols = {"time [s]": self.t, "load_pressure [Pa]": self.load_pressure,
                "discharge_pressure [Pa]": self.discharge_pressure}
        if self.flow is not None:
            cols["flow [m^3/s]"] = self.flow
        return pd.DataFrame(cols)


def _parse_header(col: str) -> tuple[str, str | None]:
    m = _HEADER.match(str(col))
    if not m:
        return str(col).strip(), None
    return m.group(1).strip().lower().replace(" ", "_"), m.group(2)


def _read_frame(path: Path):
    import pandas as pd

    suffix = path.suffix.lower()
    if not path.is_file():
        raise LspumpError(f"data file {path}: not found")
    try:
        if suffix == ".csv":
            return pd.read_csv(path, comment="#")
        if suffix in (".parquet", ".pq"):
            return pd.read_parquet(path)
    except Exception as e:  # noqa: BLE001 - any reader failure is a user error here
        raise LspumpError(f"data file {path}: cannot read ({type(e).__name__}: {e})") from None
    raise LspumpError(f"data file {path}: unsupported suffix {suffix!r}; use .csv or .parquet")


def read_sidecar(path: str | os.PathLike) -> dict:
    """The sidecar TOML next to a data file (same stem, ``.toml``), or ``{}``."""
    side = Path(path).with_suffix(".toml")
    if not side.is_file():
        return {}
    try:
        return tomllib.loads(side.read_text())
    except tomllib.TOMLDecodeError as e:
        raise LspumpError(f"sidecar file {side}: {e}") from None


def _setting(value, unit_si: str, what: str, default_unit: str) -> float:
    if isinstance(value, str):
        text = value.strip()
        try:
            v = float(text)
            v = to_si(v, default_unit, unit_si, what=what)
        except ValueError:
            v = parse_quantity(text, unit_si, what=what)
    else:
        v = to_si(float(value), default_unit, unit_si, what=what)
    if not (math.isfinite(v) and v > 0):
        raise LspumpError(f"{what}: must be a positive number, got {value!r}")
    return v


def parse_speed(value) -> float:
    """Pump speed from ``"500rpm"``, ``"52.4 rad/s"`` or a bare number (rpm) -> rad/s."""
    return _setting(value, "rad/s", "speed", "rpm")


def parse_area(value) -> float:
    """FCV area from ``"6.5e-6"`` (m²), ``"6.5 mm^2"`` -> m²."""
    return _setting(value, "m^2", "fcv_area", "m^2")


def load_test_data(path: str | os.PathLike, *, speed=None, fcv_area=None) -> TestData:
    """Read a CSV or Parquet run with columns ``time [s]``, ``load_pressure [Pa]``,
    ``discharge_pressure [Pa]`` and optionally ``flow [m^3/s]`` (other units in the bracket,
    e.g. ``bar``, ``MPa``, ``L/min``, are converted).

    Pump speed and FCV area come from the arguments or else from the sidecar TOML (same stem,
    keys ``speed`` and ``fcv_area``, values with units as strings). Pressures are gauge.

    Raises
    ------
    LspumpError
        Missing/misnamed column (with the closest names), unknown unit, NaN, non-increasing or
        duplicated time, a pressure below -1 bar gauge, a bad sidecar value.
    """
    path = Path(path)
    df = _read_frame(path)
    where = f"data file {path}"
    if len(df) < 2:
        raise LspumpError(f"{where}: needs at least 2 rows, has {len(df)}")
    cols: dict[str, tuple[str, str | None]] = {}
    for c in df.columns:
        name, unit = _parse_header(c)
        if name in cols:
            raise LspumpError(f"{where}: column {name!r} appears twice")
        cols[name] = (c, unit)
    allowed = list(REQUIRED) + list(OPTIONAL)
    for req in REQUIRED:
        if req not in cols:
            close = difflib.get_close_matches(req, list(cols), n=1, cutoff=0.5)
            hint = f"; did you mean {cols[close[0]][0]!r}?" if close else ""
            raise LspumpError(f"{where}: missing column {req!r} (expected e.g. "
                              f"'{req} [{REQUIRED[req]}]'){hint}; columns are "
                              f"{', '.join(map(repr, df.columns))}")
    for name, (orig, _) in cols.items():
        if name not in allowed:
            close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
            if close and close[0] not in cols:
                raise LspumpError(f"{where}: unknown column {orig!r}; did you mean {close[0]!r}?")
    values: dict[str, np.ndarray] = {}
    for name, si in {**REQUIRED, **OPTIONAL}.items():
        if name not in cols:
            continue
        orig, unit = cols[name]
        what = f"{where}: column {orig!r}"
        try:
            arr = np.asarray(df[orig], dtype=float)
        except (TypeError, ValueError):
            raise LspumpError(f"{what}: contains non-numeric values") from None
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.argmax(bad))
            raise LspumpError(f"{what}: {int(bad.sum())} missing/NaN value(s), first at row "
                              f"{i + 1}; fill or cut the gap")
        if unit is None or unit.strip() == "":
            unit = si
        try:
            factor = to_si(1.0, canonical_unit(unit), si, what=what)
        except LspumpError as e:
            msg = str(e)
            raise LspumpError(msg if msg.startswith(where) else f"{what}: {msg}") from None
        values[name] = arr * factor
    t = values["time"]
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.argmax(dt <= 0))
        kind = "duplicated" if dt[i] == 0 else "decreasing"
        raise LspumpError(f"{where}: column {cols['time'][0]!r} is not strictly increasing "
                          f"({kind} time {t[i + 1]:g} s at row {i + 2})")
    for name in ("load_pressure", "discharge_pressure"):
        lo = float(values[name].min())
        if lo < GAUGE_FLOOR:
            i = int(np.argmin(values[name]))
            raise LspumpError(
                f"{where}: column {cols[name][0]!r} has {lo:.4g} Pa at row {i + 2}; pressures "
                "are gauge and cannot be below -1 bar (-1e5 Pa): check the unit or the offset")
    side = read_sidecar(path)
    if speed is None and "speed" in side:
        speed = side["speed"]
    if fcv_area is None and "fcv_area" in side:
        fcv_area = side["fcv_area"]
    try:
        sp = None if speed is None else parse_speed(speed)
        ar = None if fcv_area is None else parse_area(fcv_area)
    except LspumpError as e:
        raise LspumpError(f"{where}: {e}") from None
    return TestData(t=t, load_pressure=values["load_pressure"],
                    discharge_pressure=values["discharge_pressure"],
                    flow=values.get("flow"), speed=sp, fcv_area=ar, source=str(path),
                    meta={k: v for k, v in side.items()})


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return json.dumps(str(v))


def dumps_toml(doc: dict) -> str:
    """Minimal TOML writer for ``{table: {key: scalar | inline table}}`` documents."""
    out = []
    top = {k: v for k, v in doc.items() if not isinstance(v, dict)}
    for k, v in top.items():
        out.append(f"{k} = {_toml_value(v)}")
    for table, body in doc.items():
        if not isinstance(body, dict):
            continue
        out.append(f"\n[{table}]")
        for k, v in body.items():
            out.append(f"{k} = {_toml_value(v)}")
    return "\n".join(out).lstrip("\n") + "\n"


def save_test_data(data: TestData, path: str | os.PathLike, *, sidecar: dict | None = None,
                   digits: int | None = None) -> Path:
    """Write ``data`` as CSV or Parquet (by suffix) atomically, plus a sidecar TOML with the
    speed and FCV area (and ``sidecar`` entries). ``digits`` rounds CSV values to that many
    significant digits (small files)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise LspumpError(f"output file {path}: use a .csv or .parquet suffix")
    df = data.to_frame()

    def write(tmp: str) -> None:
        if suffix == ".csv":
            df.to_csv(tmp, index=False, float_format=f"%.{digits}g" if digits else "%.10g")
        else:
            df.to_parquet(tmp, index=False)

    atomic_write(path, write)
    side: dict[str, Any] = {}
    if data.speed is not None:
        side["speed"] = f"{data.speed * 60 / (2 * math.pi):.6g} rpm"
    if data.fcv_area is not None:
        side["fcv_area"] = f"{data.fcv_area:.6g} m^2"
    side.update(sidecar or {})
    side_path = path.with_suffix(".toml")
    atomic_write(side_path, lambda tmp: Path(tmp).write_text(dumps_toml(side)))
    return path


def resample(data: TestData, rate: float = SAMPLE_RATE) -> TestData:
    """The run on a uniform grid at ``rate`` Hz (linear interpolation), starting at t = 0.

    Data already uniform at that rate are only shifted to start at 0.
    """
    t = data.t - data.t[0]
    dt = 1.0 / rate
    n = int(math.floor(t[-1] / dt + 1e-6)) + 1
    grid = np.arange(n) * dt
    if n < 2:
        raise LspumpError(f"{data.source}: run shorter than one sample at {rate:g} Hz")
    if t.size == n and np.allclose(t, grid, rtol=0, atol=1e-6 * dt):
        return dataclasses.replace(data, t=grid)

    def f(y):
        return None if y is None else np.interp(grid, t, y)

    return dataclasses.replace(data, t=grid, load_pressure=f(data.load_pressure),
                               discharge_pressure=f(data.discharge_pressure), flow=f(data.flow))


# ---------------------------------------------------------------------- test-bed simulation
def _lowpass(y: np.ndarray, fc: float | None, rate: float) -> np.ndarray:
    """4th-order Butterworth, zero phase (``None`` or <= 0: unfiltered); see
    :func:`lspump.signals.zero_phase_lowpass`."""
    if fc is None or fc <= 0:
        return y
    if fc >= 0.5 * rate:
        raise LspumpError(f"input_filter_hz must be below the Nyquist frequency {rate / 2:g} Hz")
    return zero_phase_lowpass(y, fc, rate)


@dataclass
class TestSimulation:
    """Model prediction on the data grid (uniform, starts at 0)."""

    t: np.ndarray
    discharge_pressure: np.ndarray
    flow: np.ndarray
    pump_flow: np.ndarray
    load_input: np.ndarray
    states: np.ndarray
    info: dict

    __test__ = False

    @property
    def margin(self) -> np.ndarray:
        return self.discharge_pressure - self.load_input


def settings(params: Parameters, data: TestData) -> Parameters:
    """``params`` in test-bed mode with the run's pump speed and FCV area (when given)."""
    ch: dict[str, Any] = {"load_model": "testbed"}
    if data.speed is not None:
        ch["omega_p"] = data.speed
    if data.fcv_area is not None:
        ch["A_o"] = data.fcv_area
    return params.replace(**ch)


def simulate_test(params: Parameters, data: TestData, *, input_filter_hz: float | None = 30.0,
                  rtol: float = 1e-4, atol: float = 1e-4, chunks: int | None = None,
                  progress: Callable[[float], None] | None = None,
                  resample_rate: float = SAMPLE_RATE, jit: bool | None = None) -> TestSimulation:
    """Drive the test-bed model with the measured load pressure; predict discharge pressure and
    flow on the data's (resampled, uniform) time base.

    The integration is :func:`lspump.simulate.simulate` (CVODES; the load pressure is
    interpolated linearly between the data samples inside the ODE) with ``dt_save`` = one data
    sample, so the output lands on the data grid. The run starts at the equilibrium
    (:func:`lspump.operating_point.trim`) for the first load pressure, as a test bed settled
    before the recording. ``input_filter_hz`` low-passes the measured load pressure (4th-order
    Butterworth, zero phase; ``None`` = raw). ``rtol``/``atol`` are on the scaled states.
    ``progress(fraction)`` is called after each of ``chunks`` pieces (default one per 2 s).
    ``jit`` as in :func:`~lspump.simulate.simulate` (default: the native driver when a C
    compiler is found).
    A margin droop is part of the model (``Parameters.ls_droop``), not of this layer.
    """
    from .inputs import Inputs
    from .operating_point import trim
    from .simulate import simulate

    p = settings(params, data)
    d = resample(data, resample_rate)
    p_in = _lowpass(d.load_pressure, input_filter_hz, resample_rate)
    t = d.t
    try:
        x0 = trim(p, u=np.array([p.A_o, p.omega_p, p_in[0]])).state
    except NoEquilibriumError:
        x0 = model.initial_state(p)
    n = t.size - 1
    chunks = max(1, min(chunks or int(math.ceil(t[-1] / 2.0)), n))
    cb = None if progress is None else (lambda frac, _t: progress(frac))
    res, err = None, None
    for tol in (rtol, rtol * 1e-2):  # one retry at tighter tolerance if CVODES gives up
        try:
            res = simulate(p, t_end=n / resample_rate, x0=x0,
                           inputs=Inputs.from_params(p, p_load=(t, p_in)),
                           dt_save=1.0 / resample_rate, rtol=tol, atol=atol * tol / rtol,
                           progress=cb, chunks=chunks, jit=jit)
            break
        except SolverError as e:
            err = e
    if res is None:
        raise SolverError(f"test-bed simulation of {data.source or 'the run'} failed: {err}")
    X = res.x
    out = res.outputs
    return TestSimulation(t=t, discharge_pressure=X[:, 0].copy(), flow=out["fcv_flow"],
                          pump_flow=out["pump_flow"], load_input=p_in, states=X,
                          info={"steps": int(res.solver.get("steps", 0)), "rtol": res.solver["rtol"],
                                "atol": res.solver["atol"], "input_filter_hz": input_filter_hz,
                                "wall_seconds": float(res.solver.get("wall_seconds", 0.0)),
                                "build_seconds": float(res.solver.get("build_seconds", 0.0)),
                                "integrator": res.solver.get("integrator", ""),
                                "ls_droop": float(p.ls_droop)})


# ---------------------------------------------------------------------- metrics (Eq. 25)
def rmse(w, w_hat) -> float:
    """Eq. 25: sqrt(sum((w - ŵ)²) / n)."""
    w = np.asarray(w, float)
    w_hat = np.asarray(w_hat, float)
    if w.shape != w_hat.shape or w.size == 0:
        raise LspumpError("rmse: data and model must be non-empty arrays of the same length")
    return float(np.sqrt(np.sum((w - w_hat) ** 2) / w.size))


def segment_bounds(n: int, set_points: int = SET_POINTS) -> list[tuple[int, int]]:
    """Index ranges [a, b) of consecutive sets of ``set_points`` samples; neighbouring sets share
    their boundary sample (2 s at 1 kHz = 2001 points: t = 0..2, 2..4, ...). A tail shorter than
    a full set is dropped."""
    if set_points < 2:
        raise LspumpError(f"set_points must be >= 2, got {set_points}")
    k = (n - 1) // (set_points - 1)
    if k < 2:
        raise LspumpError(f"the run has {n} samples: fewer than two sets of {set_points} points "
                          "(increasing and decreasing half need one each)")
    step = set_points - 1
    return [(i * step, i * step + set_points) for i in range(k)]


def phases(n_sets: int) -> list[str]:
    """First half of the sets increasing (I), second half decreasing (D); an odd middle set
    counts as I."""
    n_i = (n_sets + 1) // 2
    return ["I"] * n_i + ["D"] * (n_sets - n_i)


def set_rmse(w, w_hat, set_points: int = SET_POINTS) -> np.ndarray:
    """RMSE (Eq. 25) of each set of ``set_points`` samples."""
    w = np.asarray(w, float)
    w_hat = np.asarray(w_hat, float)
    return np.array([rmse(w[a:b], w_hat[a:b]) for a, b in segment_bounds(w.size, set_points)])


def summarize(values: Sequence[float], ph: Sequence[str]) -> dict:
    """``{"I": {"mean","max","min"}, "D": {...}}`` of set values by phase."""
    v = np.asarray(values, float)
    out = {}
    for key in ("I", "D"):
        sel = v[np.asarray(ph) == key]
        out[key] = {"mean": float(sel.mean()), "max": float(sel.max()), "min": float(sel.min())}
    return out


@dataclass
class ValidationResult:
    """Comparison of one run with the model (Ch. 4.1)."""

    data: TestData  # resampled, t from 0
    sim: TestSimulation
    set_points: int
    rmse_sets: np.ndarray
    set_phases: list[str]
    parameter_set: str = ""

    def sets(self) -> list[dict]:
        bounds = segment_bounds(self.data.n, self.set_points)
        out = []
        for i, ((a, b), r, ph) in enumerate(zip(bounds, self.rmse_sets, self.set_phases)):
            out.append({"index": i + 1, "phase": ph, "t_start": float(self.data.t[a]),
                        "t_end": float(self.data.t[b - 1]), "rmse_pa": float(r),
                        "mean_discharge_pa": float(self.data.discharge_pressure[a:b].mean()),
                        "mean_margin_model_pa": float(self.sim.margin[a:b].mean()),
                        "mean_margin_data_pa": float(np.mean(self.data.discharge_pressure[a:b]
                                                             - self.data.load_pressure[a:b]))})
        return out

    def summary(self) -> dict:
        """Table 3 row: mean, max, min RMSE [Pa] of the I and D sets."""
        return summarize(self.rmse_sets, self.set_phases)

    @property
    def rmse_total(self) -> float:
        a, b = 0, segment_bounds(self.data.n, self.set_points)[-1][1]
        return rmse(self.data.discharge_pressure[a:b], self.sim.discharge_pressure[a:b])

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.sets())

    def to_dict(self) -> dict:
        d = {"source": self.data.source, "parameter_set": self.parameter_set,
             "set_points": self.set_points,
             "sets": [{"index": s["index"], "phase": s["phase"], "rmse_pa": s["rmse_pa"]}
                      for s in self.sets()],
             "summary": self.summary(), "rmse_total_pa": self.rmse_total}
        if self.data.flow is not None:
            d["flow_rmse_m3s"] = rmse(self.data.flow, self.sim.flow)
        return d

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), **kw)

    def fft(self, set_index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Amplitude spectra of data and model for set ``set_index`` (1-based, Figs. 31, 33):
        (frequency [Hz], data amplitude [Pa], model amplitude [Pa])."""
        from .signals import spectrum

        bounds = segment_bounds(self.data.n, self.set_points)
        if not 1 <= set_index <= len(bounds):
            raise LspumpError(f"set index {set_index} out of range 1..{len(bounds)}")
        a, b = bounds[set_index - 1]
        t = self.data.t[a:b]
        f, ad = spectrum(t, self.data.discharge_pressure[a:b])
        _, am = spectrum(t, self.sim.discharge_pressure[a:b])
        return f, ad, am

    def plot(self, fft_set: int | None = None) -> dict:
        """Figures: discharge pressure (cf. Fig. 21), flow (Fig. 22), RMSE per set (Fig. 29),
        FFT of one set (Figs. 31, 33; default the set with the largest RMSE)."""
        from .plotting import _plt

        plt = _plt()
        figs = {}
        d, s = self.data, self.sim

        def new(name, size, xlabel, ylabel, title):
            fig, ax = plt.subplots(figsize=size)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.set_title(title, fontsize=9)
            ax.grid(True, alpha=0.3)
            figs[name] = fig
            return ax

        ax = new("pressure", (8, 3.2), "time [s]", "pressure [MPa]",
                 "pump discharge pressure (cf. Fig. 21)")
        ax.plot(d.t, d.discharge_pressure / 1e6, lw=0.6, label="data")
        ax.plot(s.t, s.discharge_pressure / 1e6, lw=0.9, label="model")
        ax.plot(d.t, d.load_pressure / 1e6, lw=0.5, alpha=0.6, label="load pressure (input)")
        ax = new("flow", (8, 3.0), "time [s]", "flow [L/min]", "flow (cf. Fig. 22)")
        if d.flow is not None:
            ax.plot(d.t, d.flow * 6e4, lw=0.6, label="data")
        ax.plot(s.t, s.flow * 6e4, lw=0.9, label="model (FCV flow)")
        ax = new("rmse", (6, 3.0), "data set", "RMSE [kPa]", "RMSE per set (cf. Fig. 29)")
        idx = np.arange(1, self.rmse_sets.size + 1)
        ph = np.asarray(self.set_phases)
        for key, mk in (("I", "o-"), ("D", "s-")):
            ax.plot(idx[ph == key], self.rmse_sets[ph == key] / 1e3, mk, ms=4, label=key)
        k = fft_set or int(np.argmax(self.rmse_sets)) + 1
        f, ad, am = self.fft(k)
        ax = new("fft", (6, 3.0), "frequency [Hz]", "amplitude [kPa]",
                 f"FFT of set {k} (cf. Figs. 31, 33)")
        sel = f <= 100
        ax.semilogy(f[sel][1:], ad[sel][1:] / 1e3, lw=0.8, label="data")
        ax.semilogy(f[sel][1:], am[sel][1:] / 1e3, lw=0.8, label="model")
        for fig in figs.values():
            fig.axes[0].legend(fontsize=8)
            fig.tight_layout()
        return figs

    def to_html(self, path: str | os.PathLike, title: str = "lspump validation report") -> Path:
        """One self-contained HTML file (figures as base64 PNG), written atomically."""
        import html

        from .report import html_img, html_page, html_table

        path = Path(path)
        s = self.summary()
        summary = [{"phase": k, "mean [kPa]": v["mean"] / 1e3, "max [kPa]": v["max"] / 1e3,
                    "min [kPa]": v["min"] / 1e3} for k, v in s.items()]
        sets = [{"set": r["index"], "phase": r["phase"], "RMSE [kPa]": r["rmse_pa"] / 1e3}
                for r in self.sets()]
        imgs = "".join(f"<h2>{html.escape(k)}</h2>{html_img(f)}" for k, f in self.plot().items())
        body = (f"<h1>{html.escape(title)}</h1><p>data: {html.escape(self.data.source)}; "
                f"parameters: {html.escape(self.parameter_set)}</p>"
                f"<h2>RMSE (Eq. 25) summary, kPa (Table 3 layout)</h2>{html_table(summary)}"
                f"{imgs}<h2>sets</h2>{html_table(sets)}")
        doc = html_page(title, body)
        atomic_write(path, lambda tmp: Path(tmp).write_text(doc))
        return path


def validate(params: Parameters, data: TestData, *, set_points: int = SET_POINTS,
             parameter_set: str = "", **sim_kw) -> ValidationResult:
    """Simulate ``data`` with ``params`` and compute the per-set RMSE (Eq. 25) and I/D split.

    ``sim_kw`` go to :func:`simulate_test` (``input_filter_hz``, ``rtol``, ``atol``,
    ``progress``, ...)."""
    d = resample(data, sim_kw.get("resample_rate", SAMPLE_RATE))
    bounds = segment_bounds(d.n, set_points)
    sim = simulate_test(params, data, **sim_kw)
    r = np.array([rmse(d.discharge_pressure[a:b], sim.discharge_pressure[a:b])
                  for a, b in bounds])
    return ValidationResult(d, sim, set_points, r, phases(len(bounds)), parameter_set)


def table3(results: Sequence[ValidationResult], labels: Sequence[str] | None = None):
    """Table-3-style DataFrame (kPa): one row per run, columns mean/max/min for I and D."""
    import pandas as pd

    rows = []
    for i, r in enumerate(results):
        s = r.summary()
        row: dict[str, Any] = {"run": labels[i] if labels else (r.data.source or f"run {i + 1}")}
        if r.data.speed is not None:
            row["speed_rpm"] = r.data.speed * 60 / (2 * math.pi)
        for stat in ("mean", "max", "min"):
            for ph in ("I", "D"):
                row[f"{stat}_{ph}_kpa"] = s[ph][stat] / 1e3
        rows.append(row)
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------- test inputs
SPEEDS_RPM = (250, 500, 750, 1000)


def fcv_area_for_flow(params: Parameters, flow: float | str) -> float:
    """FCV area that passes ``flow`` at the set's margin: A_o = Q / (C_d sqrt(2 margin / ρ))."""
    q = parse_quantity(flow, "m^3/s", what="flow") if isinstance(flow, str) else float(flow)
    if not (math.isfinite(q) and q > 0):
        raise LspumpError(f"flow must be > 0 m^3/s, got {flow!r}")
    return q / (params.C_d * math.sqrt(2 * params.margin / params.rho))


def dynamic_load_profile(*, duration: float = 60.0, step: float = 2.0, p_low: float = 2e6,
                         p_high: float = 20e6, rise: float = 0.05,
                         rate: float = SAMPLE_RATE) -> tuple[np.ndarray, np.ndarray]:
    """Load-pressure steps every ``step`` s, up from ``p_low`` to ``p_high`` in the first half
    and down again in the second (Ch. 4.1 dynamic testing); each step ramps over ``rise`` s
    (a load valve is not instantaneous)."""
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


def quasi_steady_load_profile(*, duration: float = 60.0, p_low: float = 2e6,
                              p_high: float = 20e6,
                              rate: float = SAMPLE_RATE) -> tuple[np.ndarray, np.ndarray]:
    """A slow ramp up then down (Ch. 4.1 quasi-steady testing)."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    tri = 1 - np.abs(2 * t / duration - 1)
    return t, p_low + (p_high - p_low) * tri


def make_test_inputs(params: Parameters, *, kind: str = "dynamic", speed="500 rpm",
                     flow="20 L/min", duration: float = 60.0, **profile_kw) -> dict:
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


# ---------------------------------------------------------------------- synthetic benchmark
#: the "true" variant of table2 behind the synthetic data (the droop knee and width keep their
#: defaults, 13 MPa and 0.5 MPa, and are listed in the sidecar's [true] table)
SYNTHETIC_TRUE = {"beta": 2.0e9, "V_pd": 0.008, "V_c": 0.0004, "ls_droop": 0.07}
_TRUE_KEYS = ("beta", "V_pd", "V_c", "ls_droop", "ls_droop_knee", "ls_droop_width", "margin",
              "omega_p", "A_o")
SYNTHETIC_NOISE = 45e3  # Pa rms, Table 3's RMSE floor is ~40-50 kPa
SYNTHETIC_FLOW_NOISE = 0.2 / 6e4  # m^3/s rms (0.2 L/min)


def synthetic_true_params(base: Parameters | None = None) -> Parameters:
    """The documented "true" variant of ``table2`` used to generate the synthetic data."""
    from .parameters import load

    base = base or load("table2")
    return base.replace(**SYNTHETIC_TRUE)


def make_synthetic(*, kind: str = "dynamic", speed="500 rpm", flow="20 L/min",
                   duration: float = 60.0, noise: float = SYNTHETIC_NOISE,
                   flow_noise: float = SYNTHETIC_FLOW_NOISE, seed: int = 20240,
                   digits: int = 4, params: Parameters | None = None) -> TestData:
    """Synthetic run (clearly labelled ``synthetic`` in ``meta``) from the "true" variant of
    ``table2`` (:data:`SYNTHETIC_TRUE`, margin droop ``ls_droop`` included), with Gaussian
    noise of ``noise`` Pa on both pressures and ``flow_noise`` m³/s on the flow, rounded to
    ``digits`` significant digits (as stored).

    Reproducible: same arguments -> same arrays (fixed seed).
    """
    p_true = params or synthetic_true_params()
    inp = make_test_inputs(p_true.replace(margin=2.9e6), kind=kind, speed=speed, flow=flow,
                           duration=duration)
    clean = TestData(inp["t"], inp["p_load"], inp["p_load"], None, inp["speed"],
                     inp["fcv_area"], "synthetic")
    sim = simulate_test(p_true, clean, input_filter_hz=None, rtol=1e-7, atol=1e-7)
    rng = np.random.default_rng(seed)
    n = inp["t"].size
    pl = inp["p_load"] + rng.normal(0, noise, n)
    pd_ = sim.discharge_pressure + rng.normal(0, noise, n)
    q = sim.flow + rng.normal(0, flow_noise, n)

    def rnd(x):
        return round_sig(x, digits) if digits else x

    q_lpm = rnd(q * 6e4)
    meta = {"synthetic": True, "kind": kind, "seed": seed, "noise_pa": noise,
            "flow_noise_m3s": flow_noise, "base": "table2",
            "true": {k: float(getattr(p_true, k)) for k in _TRUE_KEYS}}
    meta["true"]["A_o"] = float(inp["fcv_area"])
    meta["true"]["omega_p"] = float(inp["speed"])
    return TestData(np.round(inp["t"], 6), rnd(pl), rnd(pd_), q_lpm / 6e4, inp["speed"],
                    inp["fcv_area"], "synthetic", meta)


def synthetic_path(name: str = "synthetic_dynamic_500rpm_20lpm") -> Path:
    """Path of a shipped synthetic benchmark file (CSV)."""
    from importlib import resources

    p = Path(str(resources.files("lspump") / "data" / "synthetic" / f"{name}.csv"))
    if not p.is_file():
        raise LspumpError(f"no shipped synthetic data set {name!r}")
    return p


def round_sig(x, digits: int) -> np.ndarray:
    """``x`` rounded to ``digits`` significant digits (vectorised)."""
    x = np.asarray(x, float)
    with np.errstate(divide="ignore"):
        e = np.floor(np.log10(np.abs(np.where(x == 0, 1.0, x))))
    f = 10.0 ** (digits - 1 - e)
    return np.round(x * f) / f


def write_synthetic(path: str | os.PathLike, data: TestData, *, digits: int = 4,
                    description: str = "") -> Path:
    """Write a synthetic run as a compact CSV (MPa, L/min, ``digits`` significant digits) and
    its sidecar TOML (``synthetic = true``, the true values, the noise levels)."""
    path = Path(path)
    if path.suffix.lower() != ".csv":
        raise LspumpError(f"output file {path}: synthetic data are written as .csv")
    m = dict(data.meta)
    import pandas as pd

    cols = {"time [s]": np.char.mod("%.7g", data.t), "load_pressure [MPa]": data.load_pressure / 1e6,
            "discharge_pressure [MPa]": data.discharge_pressure / 1e6}
    if data.flow is not None:
        cols["flow [L/min]"] = data.flow * 6e4
    df = pd.DataFrame(cols)
    header = ("# SYNTHETIC test-bed run generated by lspump.validation.make_synthetic "
              "(not a measurement); see the .toml sidecar\n")

    def write(tmp: str) -> None:
        with open(tmp, "w") as fh:
            fh.write(header)
            df.to_csv(fh, index=False, float_format=f"%.{digits}g")

    atomic_write(path, write)
    side: dict[str, Any] = {
        "synthetic": True,
        "description": description or "SYNTHETIC data generated by "
        "lspump.validation.make_synthetic from a 'true' variant of table2 (the [true] table: "
        "parameter keys and values, SI); not a measurement",
        "speed": f"{data.speed * 60 / (2 * math.pi):.6g} rpm",
        "fcv_area": f"{data.fcv_area!r} m^2",
        "kind": m.get("kind", ""), "seed": int(m.get("seed", 0)),
        "duration": f"{data.duration:g} s",
        "noise": f"{m.get('noise_pa', 0):g} Pa",
        "flow_noise": f"{m.get('flow_noise_m3s', 0):g} m^3/s",
        "base": m.get("base", "table2")}
    side["true"] = {k: float(v) for k, v in m.get("true", {}).items()}
    atomic_write(path.with_suffix(".toml"), lambda tmp: Path(tmp).write_text(dumps_toml(side)))
    return path
