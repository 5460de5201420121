"""``lspump simulate --input NAME=SPEC``: time-varying model inputs from the command line.

``NAME`` is one of the model inputs ``A_o`` (FCV area [m²]), ``omega_p`` (pump speed
[rad/s]) and, in the test-bed mode (``table2``), ``p_load`` (load pressure [Pa]). ``SPEC``:

=====================================  ==========================================================
``VALUE``                              constant (``omega_p=1500rpm``, ``A_o=4.5e-5``)
``step:T:V0:V1``                       V0 before T, V1 from T + dt on (linear over one output
                                       step --dt; T on the output grid gives the same input on
                                       every integrator path)
``ramp:T0:T1:V0:V1``                   V0 until T0, linear to V1 at T1, then V1
``schedule:T0=V0,T1=V1,...``           piecewise linear through the breakpoints, held outside
``sine:MEAN:AMPLITUDE:FREQ``           MEAN + AMPLITUDE·sin(2π·FREQ·t), FREQ in Hz, below
                                       1/(4·dt)
``FILE.csv`` / ``FILE.parquet``        sampled data: a time column (``t``, ``time``, ``t [s]``,
``FILE.csv#COLUMN``                    ``t [ms]``, else the first) and the column ``NAME`` (or
                                       ``NAME [unit]``, or ``#COLUMN``, or the only other one)
=====================================  ==========================================================

Values take units (``21bar``, ``1500rpm``, ``0.4cm^2``), times ``s`` or ``ms``. Every input
is interpolated linearly and held outside its range (:class:`lspump.model.inputs.Signal`);
the CVODES paths sample it on the output grid (docs/cli.md). Every malformed spec is an
:class:`~lspump.errors.LspumpError` naming the option, the input and what is wrong.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from .._check import positive, real
from ..errors import LspumpError, LspumpWarning
from ..model.equations import INPUT_NAMES, INPUT_UNITS
from ..model.inputs import Inputs, Signal
from ..units import canonical_unit, parse_quantity, si_unit, to_si

__all__ = ["KINDS", "parse_input_specs", "input_signal", "build_inputs"]

#: the spec kinds and their fields (for help and error messages)
KINDS = {
    "step": "step:T:V0:V1",
    "ramp": "ramp:T0:T1:V0:V1",
    "schedule": "schedule:T0=V0,T1=V1,...",
    "sine": "sine:MEAN:AMPLITUDE:FREQ",
}
_OPT = "--input"


class _Placed(LspumpError):
    """An error of one ``--input NAME=SPEC`` whose message already starts with it."""


_DATA_SUFFIXES = (".csv", ".parquet")


def parse_input_specs(items: list[str] | None) -> dict[str, str]:
    """``{name: spec}`` from ``--input NAME=SPEC`` strings; a name twice, an unknown name or a
    missing ``=`` is an error.

    Parameters
    ----------
    items : list of str or None
        ``--input NAME=SPEC`` strings.
    """
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise LspumpError(
                f"{_OPT} {item!r}: expected NAME=SPEC with NAME one of "
                f"{', '.join(INPUT_NAMES)}, e.g. {_OPT} A_o=step:1s:3.75e-5:4.5e-5"
            )
        name, spec = (s.strip() for s in item.split("=", 1))
        if name not in INPUT_NAMES:
            raise LspumpError(
                f"{_OPT} {item!r}: unknown input {name!r}; inputs are {', '.join(INPUT_NAMES)}"
            )
        if spec == "":
            raise LspumpError(f"{_OPT} {item!r}: empty spec for {name}")
        if name in out:
            raise LspumpError(
                f"{_OPT}: {name} is given twice ({name}={out[name]} and {name}={spec})"
            )
        out[name] = spec
    return out


def _value(text: str, name: str, what: str) -> float:
    return parse_quantity(text.strip(), INPUT_UNITS[name], what=what)


def _time(text: str, name: str, what: str) -> float:
    return real(parse_quantity(text.strip(), "s", what=what), what, lo=0.0, unit="s")


def _fields(spec: str, name: str, kind: str) -> list[str]:
    parts = spec.split(":")[1:]
    n = KINDS[kind].count(":")
    if len(parts) != n or any(p.strip() == "" for p in parts):
        raise _Placed(
            f"{_OPT} {name}={spec}: {kind} takes {n} fields, {KINDS[kind]}, got {len(parts)}"
        )
    return parts


def input_signal(name: str, spec: str, *, dt: float, t_end: float) -> Signal:
    """The :class:`Signal` of one ``--input NAME=SPEC`` for a run of ``t_end`` s saved every
    ``dt`` s (the step's rise time and the sine's sampling).

    Parameters
    ----------
    name : {"A_o", "omega_p", "p_load"}
        The input (:data:`~lspump.model.equations.INPUT_NAMES`).
    spec : str
        Its ``--input`` spec.
    dt : float
        Output step of the run [s], > 0.
    t_end : float
        End time of the run [s], > 0.
    """
    kind = spec.split(":", 1)[0].strip().lower() if ":" in spec else ""
    where = f"{_OPT} {name}={spec}"
    try:
        if Path(spec.split("#", 1)[0]).suffix.lower() in _DATA_SUFFIXES:
            return _from_file(name, spec, t_end, dt)
        if kind == "":
            return Signal.constant(_value(spec, name, "value"), name)
        if kind == "step":
            T_text, v0, v1 = _fields(spec, name, kind)
            T = _time(T_text, name, "step time")
            return Signal(
                np.array([T, T + dt]),
                np.array([_value(v0, name, "V0"), _value(v1, name, "V1")]),
                name,
            )
        if kind == "ramp":
            t0_text, t1_text, v0, v1 = _fields(spec, name, kind)
            t0, t1 = _time(t0_text, name, "T0"), _time(t1_text, name, "T1")
            if t1 <= t0:
                raise _Placed(f"{where}: the ramp must end after it starts (T1 > T0)")
            return Signal(
                np.array([t0, t1]), np.array([_value(v0, name, "V0"), _value(v1, name, "V1")]), name
            )
        if kind == "schedule":
            body = spec.split(":", 1)[1].strip()
            points = [p.strip() for p in body.split(",")]
            if not body or any("=" not in p for p in points):
                raise _Placed(
                    f"{where}: a schedule is {KINDS['schedule']} "
                    "(comma-separated TIME=VALUE breakpoints)"
                )
            ts = [_time(p.split("=", 1)[0], name, "schedule time") for p in points]
            vs = [_value(p.split("=", 1)[1], name, "schedule value") for p in points]
            if any(b <= a for a, b in zip(ts, ts[1:])):
                raise _Placed(f"{where}: schedule times must be strictly increasing")
            return Signal(np.array(ts), np.array(vs), name)
        if kind == "sine":
            mean_text, amp_text, freq = _fields(spec, name, kind)
            mean, amp = _value(mean_text, name, "MEAN"), _value(amp_text, name, "AMPLITUDE")
            f = positive(parse_quantity(freq.strip(), "Hz", what="FREQ"), "FREQ", unit="Hz")
            if f > 1.0 / (4.0 * dt):
                raise _Placed(
                    f"{where}: {f:g} Hz is above 1/(4 dt) = {1 / (4 * dt):g} Hz "
                    "for --dt; use a smaller --dt"
                )
            t = np.linspace(0.0, t_end, int(round(t_end / dt)) + 1)
            return Signal(t, mean + amp * np.sin(2 * np.pi * f * t), name)
    except _Placed:
        raise
    except LspumpError as e:
        raise _Placed(f"{where}: {e}") from None
    raise _Placed(
        f"{where}: unknown kind {kind!r}; a spec is a VALUE, "
        f"{', '.join(KINDS.values())} or a .csv/.parquet file"
    )


_TIME_NAMES = ("t", "time")
_HEADER = re.compile(r"^\s*(.*?)\s*(?:\[(.*)\])?\s*$")


def _split_header(col: str) -> tuple[str, str | None]:
    m = _HEADER.match(str(col))
    if m is None:  # a name with a line break: no unit in it
        return str(col), None
    return m.group(1), (m.group(2).strip() if m.group(2) is not None else None)


def _column_factor(col: str, si: str) -> float:
    """SI factor of a ``name [unit]`` header (1 without a unit)."""
    unit = _split_header(col)[1]
    if not unit:
        return 1.0
    try:
        u = canonical_unit(unit)
    except LspumpError as e:
        raise LspumpError(f"column {col!r}: {e}") from None
    if si_unit(u) != si_unit(si):
        raise LspumpError(f"column {col!r} is in {unit}, not a unit of {si}")
    return to_si(1.0, u)


def _from_file(name: str, spec: str, t_end: float, dt: float) -> Signal:
    import pandas as pd

    path_text, _, column = spec.partition("#")
    path = Path(path_text)
    where = f"{_OPT} {name}={spec}"
    if not path.is_file():
        raise _Placed(f"{where}: no such file {path}")
    try:
        df = pd.read_parquet(path) if path.suffix.lower() == ".parquet" else pd.read_csv(path)
    except Exception as e:  # any parser failure is the file's fault: one line
        raise _Placed(f"{where}: cannot read {path}: {' '.join(str(e).split())[:200]}") from None
    if df.shape[1] < 2 or df.shape[0] < 1:
        raise _Placed(
            f"{where}: {path} needs a time column and a value column with at least "
            f"one row (has {df.shape[1]} columns, {df.shape[0]} rows)"
        )
    cols = [str(c) for c in df.columns]
    tcol = next((c for c in cols if _split_header(c)[0].lower() in _TIME_NAMES), cols[0])
    others = [c for c in cols if c != tcol]
    if column:
        matches = [c for c in others if c == column or _split_header(c)[0] == column]
        if not matches:
            raise _Placed(f"{where}: no column {column!r} in {path} (columns: {', '.join(cols)})")
    else:  # the input's own column, else a single unnamed one (not another input's)
        matches = [c for c in others if _split_header(c)[0] == name] or (
            others if len(others) == 1 and _split_header(others[0])[0] not in INPUT_NAMES else []
        )
        if not matches:
            raise _Placed(
                f"{where}: {path} has no column {name!r} (columns: "
                f"{', '.join(cols)}); name one with {path_text}#COLUMN"
            )
    vcol = matches[0]

    def numbers(col: str) -> np.ndarray:
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        bad = np.nonzero(~np.isfinite(v))[0]
        if bad.size:
            raise _Placed(
                f"{where}: column {col!r} row {bad[0] + 2} of {path} is not a "
                f"finite number ({df[col].iloc[bad[0]]!r})"
            )
        return v

    t, v = numbers(tcol), numbers(vcol)
    t = t * _column_factor(tcol, "s")
    v = v * _column_factor(vcol, INPUT_UNITS[name])
    if t.size > 1 and np.any(np.diff(t) <= 0):
        k = int(np.nonzero(np.diff(t) <= 0)[0][0])
        raise _Placed(f"{where}: times in {tcol!r} must increase strictly (row {k + 3} of {path})")
    if t.size > 2 and float(np.median(np.diff(t))) < 0.5 * dt:
        warnings.warn(
            f"{where}: the data are sampled every {float(np.median(np.diff(t))):g} s, "
            f"finer than --dt {dt:g} s; the integrator sees them on the --dt grid",
            LspumpWarning,
            stacklevel=2,
        )
    if t[-1] < t_end:
        warnings.warn(
            f"{where}: the data end at {t[-1]:g} s; held at the last value to --t-end {t_end:g} s",
            LspumpWarning,
            stacklevel=2,
        )
    return Signal(t, v, name)


def build_inputs(params, specs: dict[str, str], *, dt: float, t_end: float) -> Inputs | None:
    """The :class:`Inputs` of a parameter set with the ``--input`` overrides, or ``None``
    without any (the set's constant inputs). ``p_load`` exists only in the test-bed mode.

    Parameters
    ----------
    params : Parameters or ParameterSet
        The parameter set.
    specs : dict of str to str
        ``{name: spec}`` of the ``--input`` options (:func:`parse_input_specs`).
    dt : float
        Output step of the run [s], > 0.
    t_end : float
        End time of the run [s], > 0.
    """
    if not specs:
        return None
    if "p_load" in specs and params.load_model != "testbed":
        raise LspumpError(
            f"{_OPT} p_load: the load pressure is an input only in the test-bed "
            "mode (load_model = 'testbed', e.g. --params table2); this set computes "
            "it as the state x3"
        )
    signals = {k: input_signal(k, v, dt=dt, t_end=t_end) for k, v in specs.items()}
    return Inputs.from_params(params, **signals)
