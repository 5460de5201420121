"""Units: conversion to SI."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from lspump.units import parse_quantity


@given(st.floats(min_value=1e-3, max_value=1e3, allow_nan=False))
def test_pressure_units_roundtrip(v):
    assert parse_quantity(f"{v!r}bar", "Pa") == pytest.approx(v * 1e5)
    assert parse_quantity(f"{v!r} MPa", "Pa") == pytest.approx(v * 1e6)
