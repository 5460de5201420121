"""Model inputs: signals and schedules."""

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model.inputs import Signal


def test_bad_input_signal():
    with pytest.raises(LspumpError, match="strictly increasing"):
        Signal(np.array([0.0, 1.0, 1.0]), np.array([1.0, 2.0, 3.0]), "p_load")
    with pytest.raises(LspumpError, match="NaN"):
        Signal(np.array([0.0, 1.0]), np.array([1.0, np.nan]), "p_load")
