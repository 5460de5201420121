"""Test inputs of Ch. 4.1."""

from __future__ import annotations

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model.sets import load
from lspump.testbed import profiles


def test_fcv_area_for_flow():
    p = load("table2")
    a = profiles.fcv_area_for_flow(p, "20 L/min")
    assert a == pytest.approx(20e-3 / 60 / (0.62 * np.sqrt(2 * 2.9e6 / 850)))
    with pytest.raises(LspumpError):
        profiles.fcv_area_for_flow(p, "20 bar")
