"""Helpers of the campaign tests."""

import numpy as np
import pytest


def assert_bit_identical(a, b, drop=()):
    """Two result frames hold the same rows bit for bit (floats compared as their bytes, NaN
    included; list columns element by element)."""
    a = a.drop(columns=list(drop)).reset_index(drop=True)
    b = b.drop(columns=list(drop)).reset_index(drop=True)
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b)
    for c in a.columns:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.int64), y.view(np.int64)), c
        elif x.dtype == object and len(x) and isinstance(x[0], np.ndarray):
            assert all(
                np.array_equal(np.asarray(u).view(np.int64), np.asarray(v).view(np.int64))
                for u, v in zip(x, y)
            ), c
        else:
            assert a[c].equals(b[c]), c


@pytest.fixture
def bit_identical():
    return assert_bit_identical
