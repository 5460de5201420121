"""Time-varying model inputs: FCV area A_o, pump speed omega_p, load pressure p_load.

Each input is a constant, a schedule of ``(time, value)`` breakpoints, or sampled data; all
three are linearly interpolated in time and held constant outside their range. The test-bed
mode of Ch. 4.1 feeds the measured load pressure through ``p_load``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .._check import real
from ..errors import LspumpError, LspumpTypeError
from .equations import INPUT_NAMES, INPUT_UNITS

__all__ = ["Signal", "Inputs", "as_signal", "INPUT_LIMITS"]

#: Physical limits of the inputs [SI]: an FCV area cannot be negative, the pump turns forward
#: (0 = stopped), a gauge load pressure cannot be below -1 bar.
INPUT_LIMITS = {"A_o": (0.0, 0.1), "omega_p": (0.0, 2000.0), "p_load": (-1e5, 1e8)}


@dataclass(frozen=True)
class Signal:
    """A scalar signal of time: ``value(t)`` by linear interpolation of ``(times, values)``.

    Parameters
    ----------
    times : ndarray
        Sample times [s], finite and strictly increasing.
    values : ndarray
        Values at those times [SI unit of the signal], finite, same length; held constant
        outside ``times``.
    name : str
        Name used in error messages (``"A_o"``, ``"p_load"``, ...).
    """

    times: np.ndarray
    values: np.ndarray
    name: str = "signal"

    def __post_init__(self):
        try:
            t = np.asarray(self.times, dtype=float)
            v = np.asarray(self.values, dtype=float)
        except (TypeError, ValueError):
            raise LspumpTypeError(f"input {self.name}: times and values must be numbers") from None
        if t.ndim != 1 or v.shape != t.shape or t.size == 0:
            raise LspumpError(f"input {self.name}: times and values must be 1-D of equal length")
        if not np.all(np.isfinite(t)) or not np.all(np.isfinite(v)):
            raise LspumpError(f"input {self.name}: contains NaN or inf")
        if t.size > 1 and np.any(np.diff(t) <= 0):
            raise LspumpError(f"input {self.name}: times must be strictly increasing")
        if self.name in INPUT_LIMITS:
            lo, hi = INPUT_LIMITS[self.name]
            if v.min() < lo or v.max() > hi:
                bad = v.min() if v.min() < lo else v.max()
                valid = f"{lo:g} .. {hi:g} {INPUT_UNITS[self.name]}"
                raise LspumpError(
                    f"input {self.name}: value {bad:g} {INPUT_UNITS[self.name]} is outside {valid}",
                    argument=self.name,
                    value=float(bad),
                    valid=valid,
                )
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)

    @classmethod
    def constant(cls, value: float, name: str = "signal") -> "Signal":
        """A constant signal (``value`` a real number; ``bool`` is refused).

        Parameters
        ----------
        value : float
            The value [SI unit of the signal].
        name : str
            Name used in error messages.
        """
        return cls(np.array([0.0]), np.array([real(value, name)]), name)

    @classmethod
    def schedule(cls, points: Sequence[tuple[float, float]], name: str = "signal") -> "Signal":
        """Piecewise-linear schedule through ``[(t0, v0), (t1, v1), ...]``.

        Parameters
        ----------
        points : sequence of (float, float)
            ``(time [s], value [SI unit of the signal])`` pairs, times strictly increasing.
        name : str
            Name used in error messages.
        """
        try:
            arr = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            raise LspumpTypeError(
                f"input {name}: a schedule is a list of (time, value) pairs, got {points!r}"
            ) from None
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise LspumpError(f"input {name}: a schedule is a list of (time, value) pairs")
        return cls(arr[:, 0], arr[:, 1], name)

    @property
    def is_constant(self) -> bool:
        return self.values.size == 1 or bool(np.all(self.values == self.values[0]))

    def __call__(self, t):
        if self.values.size == 1:
            return np.full(np.shape(t), self.values[0]) if np.ndim(t) else float(self.values[0])
        return np.interp(t, self.times, self.values)


@dataclass(frozen=True)
class Inputs:
    """The model inputs as :class:`Signal` objects (SI): the three every system has, then the
    inputs of a system's components (``extra``, in the system's input order).

    Parameters
    ----------
    A_o : Signal
        FCV orifice area [m²].
    omega_p : Signal
        Pump shaft speed [rad/s].
    p_load : Signal
        Load pressure [Pa] (the test-bed mode's input; 0 in the motor mode).
    extra : tuple of (str, Signal)
        The component inputs ``COMPONENT.NAME`` of a system [SI], in the system's order.
    """

    A_o: Signal
    omega_p: Signal
    p_load: Signal
    extra: tuple = ()

    @classmethod
    def from_params(cls, p, **overrides) -> "Inputs":
        """Constant inputs of a parameter set; keyword overrides may be numbers, Signals or
        ``(times, values)`` tuples (e.g. ``p_load=(t, measured)``).

        Parameters
        ----------
        p : Parameters or ParameterSet
            The set whose constant ``A_o`` and ``omega_p`` are the defaults (and whose
            components' parameters are the defaults of their inputs).
        **overrides
            ``A_o`` [m²], ``omega_p`` [rad/s], ``p_load`` [Pa], or ``flow`` [m³/s] (converted
            to the FCV area that passes it), or a component input (``**{"boom.force": f}``):
            each a number, a :class:`Signal` or a ``(times [s], values)`` tuple.
        """
        params = getattr(p, "params", p)
        base = {"A_o": p.A_o, "omega_p": p.omega_p, "p_load": 0.0}
        names = list(INPUT_NAMES)
        circuit = getattr(params, "circuit", None)
        if circuit is not None:
            from .equations import default_inputs

            sysm = params.system
            u0 = default_inputs(params)
            for i, n in enumerate(sysm.input_names[len(INPUT_NAMES) :], start=len(INPUT_NAMES)):
                base[n] = float(u0[i])
                names.append(n)
        out = {}
        for k in names:
            v = overrides.pop(k, base[k])
            out[k] = as_signal(v, k)
            if k not in INPUT_NAMES:
                _check_limits(out[k], params.system.input_specs[k][1])
        if overrides:
            raise LspumpError(
                f"unknown input(s) {sorted(overrides)}; inputs are {', '.join(names)}",
                argument=sorted(overrides)[0],
                valid=", ".join(names),
            )
        extra = tuple((n, out.pop(n)) for n in names[len(INPUT_NAMES) :])
        return cls(**out, extra=extra)

    @property
    def names(self) -> tuple[str, ...]:
        """Every input's name, in ``u`` order."""
        return tuple(INPUT_NAMES) + tuple(n for n, _ in self.extra)

    def signal(self, name: str) -> Signal:
        """The signal of input ``name``.

        Parameters
        ----------
        name : str
            An input's name (``"A_o"``, ``"boom.force"``).
        """
        if name in INPUT_NAMES:
            return getattr(self, name)
        for n, s in self.extra:
            if n == name:
                return s
        raise LspumpError(f"unknown input {name!r}; inputs are {', '.join(self.names)}")

    def at(self, t) -> np.ndarray:
        """Input values at times ``t``: shape (len(t), n_u), or (n_u,) for a scalar time
        (n_u = 3 for the thesis's circuits).

        Parameters
        ----------
        t : float or array_like
            Time(s) [s].
        """
        cols = [self.A_o(t), self.omega_p(t), self.p_load(t)] + [s(t) for _, s in self.extra]
        return np.column_stack(cols) if np.ndim(t) else np.array(cols, dtype=float)

    @property
    def is_constant(self) -> bool:
        return (
            self.A_o.is_constant
            and self.omega_p.is_constant
            and self.p_load.is_constant
            and all(s.is_constant for _, s in self.extra)
        )


def _check_limits(sig: Signal, spec) -> None:
    """A component input's values inside its InputSpec limits, or an error naming it."""
    lo, hi = spec.limits
    bad = [v for v in (sig.values.min(), sig.values.max()) if not lo <= v <= hi]
    if bad:
        valid = f"{lo:g} .. {hi:g} {spec.unit}"
        raise LspumpError(
            f"input {sig.name}: value {bad[0]:g} {spec.unit} is outside {valid}",
            argument=sig.name,
            value=float(bad[0]),
            valid=valid,
        )


def as_signal(v, name: str) -> Signal:
    """A :class:`Signal` from a Signal, a number, ``(times, values)`` or ``[(t, v), ...]``.

    Parameters
    ----------
    v : Signal, float, (array_like, array_like) or sequence of (float, float)
        A signal, a constant [SI unit of the input], ``(times [s], values)`` or a schedule
        ``[(t [s], value), ...]``.
    name : str
        The input's name (``"A_o"``, ``"omega_p"``, ``"p_load"``), in messages.
    """
    if isinstance(v, Signal):
        return Signal(v.times, v.values, name)  # re-checked against this input's limits
    if isinstance(v, (str, bytes)):
        raise LspumpTypeError(
            f"input {name}: {v!r} is not a number, a (times, values) pair or a schedule",
            argument=name,
            value=v,
            valid="a number, a (times, values) pair or a schedule",
        )
    if isinstance(v, tuple) and len(v) == 2:
        return Signal(np.asarray(v[0]), np.asarray(v[1]), name)
    if np.ndim(v) == 0:
        return Signal.constant(v, name)
    return Signal.schedule(v, name)
