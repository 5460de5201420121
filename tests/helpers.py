"""Helpers shared by the test modules (``tests`` is on pytest's ``pythonpath``)."""

import pytest


def native_or_skip():
    """Skip where the native CVODES driver cannot be built (no C compiler): there the fallback
    to CasADi's interface is by design. Every machine of this project's kind has gcc."""
    from lspump.solve import native

    if not native.available():
        pytest.skip("no C compiler on this machine: the native path falls back by design")


def quad_roots(b, c):
    """Roots of s^2 + b s + c."""
    import numpy as np

    return np.roots([1, b, c])


def half_unit(printed: str) -> float:
    """Half a unit in the last printed digit of ``printed`` ("4471" -> 0.5, "1.1866e-2" ->
    5e-7, "+3.34" -> 0.005): the printing precision of a number copied from the thesis or the
    docs."""
    import decimal

    exp = decimal.Decimal(printed.strip().lstrip("+")).as_tuple().exponent
    assert isinstance(exp, int), printed
    return 0.5 * 10.0**exp


def assert_printed(value: float, printed: str, what: str = "") -> None:
    """``value`` rounds to the printed number: |value - printed| <= half a unit in its last
    digit (the tolerance is the printing precision, nothing fitted)."""
    ref = float(printed)
    assert abs(value - ref) <= half_unit(printed) * (1 + 1e-9), (what, value, printed)


def assert_documented_difference(value: float, thesis: str, percent: str, where: str) -> None:
    """``value`` differs from the thesis's printed number ``thesis`` by ``percent`` %, as
    documented in docs/reconciliations.md ``where`` (e.g. "R12"). The tolerance is the printing
    precision of both printed numbers (half a unit in their last digits), propagated."""
    t, d = float(thesis), float(percent) / 100
    tol = half_unit(percent) / 100 + (1 + d) * half_unit(thesis) / abs(t)
    measured = value / t - 1
    assert abs(measured - d) <= tol * (1 + 1e-9), (
        f"{where}: documented {percent} % from the thesis's {thesis}, measured "
        f"{100 * measured:+.4f} % (value {value!r})"
    )


def central_difference_jacobian(p, x, u=None, rel: float = 1e-6):
    """d f / d x of the plain-Python right-hand side (``model.rhs_float``) by central
    differences, step ``rel`` times each state's scale, written here: independent of the AD
    Jacobian behind trim's eigenvalues."""
    import numpy as np

    from lspump.model import equations as model

    x = np.asarray(x, dtype=float)
    c = list(model.constants(p))
    u = list(model.default_inputs(p) if u is None else u)
    scale = model.state_scale(p)
    J = np.zeros((x.size, x.size))
    for j in range(x.size):
        e = np.zeros(x.size)
        e[j] = rel * scale[j]
        fp = np.array(model.rhs_float(x + e, u, c, p.model_key))
        fm = np.array(model.rhs_float(x - e, u, c, p.model_key))
        J[:, j] = (fp - fm) / (2 * e[j])
    return J


def stability_boundary(p, key: str, lo: float, hi: float, rel: float = 1e-10):
    """The value of parameter ``key`` in [lo, hi] where trim's stability verdict changes, by
    bisection (each step a fresh Newton solve and its eigenvalues): an independent reference for
    a Hopf point found by continuation. Returns ``(value, frequency_hz)``, the frequency being
    that of the critical pair there. The verdicts at ``lo`` and ``hi`` must differ."""
    import math

    import numpy as np

    from lspump.solve.operating_point import trim

    def stable(v):
        return trim(p.replace(**{key: v})).stable

    s_lo, s_hi = stable(lo), stable(hi)
    assert s_lo != s_hi, (key, lo, hi, s_lo)
    while abs(hi - lo) > rel * max(abs(lo), abs(hi)):
        mid = 0.5 * (lo + hi)
        if stable(mid) == s_lo:
            lo = mid
        else:
            hi = mid
    value = 0.5 * (lo + hi)
    ev = trim(p.replace(**{key: value})).eigenvalues
    crit = ev[np.argmax(ev.real + 1e-12 * np.abs(ev.imag))]
    return value, abs(crit.imag) / (2 * math.pi)
