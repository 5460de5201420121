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
