"""One argument checker for every public entry point.

Each function takes the value, the argument's ``name`` (as the user wrote it: ``"segments"``,
``"--t-end"``, ``"[orbit] tol"``), and the constraint; it returns the value converted to a
plain Python type (``float``, ``int``, ``bool``, ``str``, or a float :class:`numpy.ndarray`)
or raises an :class:`~lspump.errors.ArgumentError` (a :class:`~lspump.errors.LspumpError`;
:class:`~lspump.errors.ArgumentTypeError` for a wrong type) whose message names the
argument, the value and the valid range, and whose attributes ``argument``, ``value`` and
``valid`` carry them for callers that re-place the error (a TOML table, a CLI option): no
caller ever parses an error message.

NumPy scalars are accepted wherever Python numbers are (``np.int64(2)`` is a whole number,
``np.float32(1e-6)`` a real number); ``bool`` and ``numpy.bool_`` are never numbers.
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .errors import ArgumentError, ArgumentTypeError

__all__ = [
    "real",
    "integer",
    "positive",
    "boolean",
    "choice",
    "array",
    "is_real",
    "is_integer",
    "range_text",
    "did_you_mean",
]


def _prefix(name: str) -> str:
    return f"{name} " if name else ""


def did_you_mean(name: str, options: Iterable[str], n: int = 2, cutoff: float = 0.5) -> str:
    """``"; did you mean 'a' or 'b'?"`` for the options close to ``name``, else ``""``.

    Parameters
    ----------
    name : str
        The unknown name given.
    options : iterable of str
        The valid names.
    n : int
        Suggestions at most, >= 1.
    cutoff : float
        Similarity threshold of :func:`difflib.get_close_matches` [-], in [0, 1].
    """
    close = difflib.get_close_matches(name, list(options), n=n, cutoff=cutoff)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


def _is_number(value: Any, kind: type) -> bool:
    """``value`` (a 0-d array unwrapped) is an instance of ``kind`` and not a bool."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    return isinstance(value, kind) and not isinstance(value, (bool, np.bool_))


def is_real(value: Any) -> bool:
    """True for a real number (Python or NumPy, 0-d array included), False for ``bool``.

    Parameters
    ----------
    value : object
        Any value.
    """
    return _is_number(value, numbers.Real)


def is_integer(value: Any) -> bool:
    """True for a whole number (``int`` or a NumPy integer), False for ``bool`` and floats.

    Parameters
    ----------
    value : object
        Any value.
    """
    return _is_number(value, numbers.Integral)


def _fmt(v: float) -> str:
    """A bound in words: whole numbers below a million in full, others as ``%g``."""
    if abs(v) < 1e6 and (isinstance(v, int) or (isinstance(v, float) and v.is_integer())):
        return str(int(v))
    return f"{v:g}"


def range_text(
    lo: float | None, hi: float | None, lo_open: bool = False, hi_open: bool = False
) -> str:
    """The valid range in words: ``"in [1e-14, 0.1]"``, ``"> 0"``, ``">= 1"``.

    Parameters
    ----------
    lo, hi : float or None
        The bounds [unit of the quantity]; ``None`` for open-ended.
    lo_open, hi_open : bool
        Exclude the bound itself.
    """
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {_fmt(lo)}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {_fmt(hi)}"
    return "finite"


def _in_range(v: float, lo, hi, lo_open: bool, hi_open: bool) -> bool:
    if lo is not None and (v <= lo if lo_open else v < lo):
        return False
    if hi is not None and (v >= hi if hi_open else v > hi):
        return False
    return True


def real(
    value: Any,
    name: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """``value`` as a finite ``float`` in the range given by ``lo``/``hi`` (closed unless
    ``lo_open``/``hi_open``); ``unit`` [text] is appended to the range in the message.

    Parameters
    ----------
    value : float
        The value given (a Python or NumPy real number; ``bool`` is refused).
    name : str
        The argument's name as the user wrote it.
    lo, hi : float, optional
        The bounds [unit of the quantity]; ``None`` for open-ended.
    lo_open, hi_open : bool
        Exclude the bound itself.
    unit : str
        Unit shown after the range in the message (``"s"``, ``"Pa"``).
    """
    valid = range_text(lo, hi, lo_open, hi_open) + (f" {unit}" if unit else "")
    if lo is None and hi is None:
        word = f"finite number [{unit}]" if unit else "finite number"
    else:
        word = f"number {valid}"
    if not is_real(value):
        raise ArgumentTypeError(
            f"{_prefix(name)}must be a {word}, got {value!r}",
            argument=name,
            value=value,
            valid=valid,
        )
    v = float(value)
    if not math.isfinite(v) or not _in_range(v, lo, hi, lo_open, hi_open):
        raise ArgumentError(
            f"{_prefix(name)}must be a {word}, got {value!r}",
            argument=name,
            value=value,
            valid=valid,
        )
    return v


def positive(value: Any, name: str, *, unit: str = "") -> float:
    """``value`` as a finite ``float`` > 0.

    Parameters
    ----------
    value : float
        The value given (a Python or NumPy real number; ``bool`` is refused).
    name : str
        The argument's name as the user wrote it (``"segments"``, ``"--t-end"``, ``"[orbit] tol"``).
    unit : str
        Unit shown after the range in the message (``"s"``, ``"Pa"``).
    """
    return real(value, name, lo=0.0, lo_open=True, unit=unit)


def integer(value: Any, name: str, *, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an ``int`` in ``lo..hi`` (both inclusive, either may be open-ended). A
    float with an integral value (``2.0``) is refused: a count is written as a whole number.

    Parameters
    ----------
    value : int
        The value given (a Python or NumPy integer; ``bool`` and floats are refused).
    name : str
        The argument's name as the user wrote it.
    lo, hi : int, optional
        Inclusive bounds; ``None`` for open-ended.
    """
    valid = range_text(lo, hi) if (lo is not None or hi is not None) else "a whole number"
    word = "whole number" if (lo is None and hi is None) else f"whole number {valid}"
    if not is_integer(value):
        raise ArgumentTypeError(
            f"{_prefix(name)}must be a {word}, got {value!r}",
            argument=name,
            value=value,
            valid=valid,
        )
    v = int(value)
    if not _in_range(v, lo, hi, False, False):
        raise ArgumentError(
            f"{_prefix(name)}must be a {word}, got {v}",
            argument=name,
            value=value,
            valid=valid,
        )
    return v


def boolean(value: Any, name: str) -> bool:
    """``value`` as a ``bool`` (``True``/``False`` or ``numpy.bool_`` only).

    Parameters
    ----------
    value : bool
        The value given (``True``, ``False`` or a ``numpy.bool_``).
    name : str
        The argument's name as the user wrote it (``"segments"``, ``"--t-end"``, ``"[orbit] tol"``).
    """
    if not isinstance(value, (bool, np.bool_)):
        raise ArgumentTypeError(
            f"{_prefix(name)}must be True or False, got {value!r}",
            argument=name,
            value=value,
            valid="True or False",
        )
    return bool(value)


def choice(value: Any, name: str, choices: Iterable[str]) -> str:
    """``value`` as one of the strings ``choices``; the message lists them and suggests the
    nearest.

    Parameters
    ----------
    value : str
        The value given.
    name : str
        The argument's name as the user wrote it (``"segments"``, ``"--t-end"``, ``"[orbit] tol"``).
    choices : iterable of str
        The valid values.
    """
    options = list(choices)
    valid = ", ".join(repr(c) for c in options)
    if not isinstance(value, str):
        raise ArgumentTypeError(
            f"{_prefix(name)}must be one of {valid}, got {value!r}",
            argument=name,
            value=value,
            valid=valid,
        )
    if value not in options:
        raise ArgumentError(
            f"{_prefix(name)}must be one of {valid}, got {value!r}{did_you_mean(value, options)}",
            argument=name,
            value=value,
            valid=valid,
        )
    return value


def array(
    value: Any,
    name: str,
    *,
    shape: Sequence[int | None] | None = None,
    finite: bool = True,
    min_size: int = 0,
) -> np.ndarray:
    """``value`` as a float array; ``shape`` with ``None`` for any length on that axis
    (``(None,)`` a vector, ``(8,)`` eight values, ``(None, 8)`` rows of eight); ``finite``
    refuses NaN and infinity; ``min_size`` the fewest elements.

    Parameters
    ----------
    value : array_like
        The value given.
    name : str
        The argument's name as the user wrote it (``"x0"``, ``"--x0"``, ``"[sim] x0"``).
    shape : sequence of int or None, optional
        Required shape, ``None`` for any length on that axis; default any shape.
    finite : bool
        Refuse NaN and infinity.
    min_size : int
        The fewest elements, >= 0.
    """
    want = (
        "an array"
        if shape is None
        else "an array of shape (" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
    )
    if isinstance(value, (str, bytes, bool, np.bool_)) or value is None:
        raise ArgumentTypeError(
            f"{_prefix(name)}must be {want} of numbers, got {value!r}",
            argument=name,
            value=value,
            valid=want,
        )
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentTypeError(
            f"{_prefix(name)}must be {want} of numbers, got {value!r}",
            argument=name,
            value=value,
            valid=want,
        ) from None
    if shape is not None and (
        a.ndim != len(shape) or any(s is not None and n != s for n, s in zip(a.shape, shape))
    ):
        raise ArgumentError(
            f"{_prefix(name)}must be {want}, got shape {a.shape}",
            argument=name,
            value=value,
            valid=want,
        )
    if a.size < min_size:
        raise ArgumentError(
            f"{_prefix(name)}must have at least {min_size} values, got {a.size}",
            argument=name,
            value=value,
            valid=f"at least {min_size} values",
        )
    if finite and not np.all(np.isfinite(a)):
        raise ArgumentError(
            f"{_prefix(name)}must hold finite numbers only (no NaN or infinity)",
            argument=name,
            value=value,
            valid="finite numbers",
        )
    return a
