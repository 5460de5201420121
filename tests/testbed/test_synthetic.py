"""The shipped synthetic run: flagged synthetic, reproducible."""

from __future__ import annotations

import numpy as np

from lspump.testbed import data, synthetic

SHIPPED = synthetic.synthetic_path()


def test_shipped_file_is_synthetic_and_reproducible():
    d = data.load_test_data(SHIPPED)
    assert d.meta["synthetic"] is True and "synthetic" in SHIPPED.name
    assert d.n == 60001 and d.meta["true"]["beta"] == 2.0e9
    # the droop of the "true" variant is an ordinary parameter key of the model
    assert d.meta["true"]["ls_droop"] == 0.07 and d.meta["true"]["ls_droop_knee"] == 13e6
    assert not any(k.startswith("droop") for k in d.meta["true"])
    assert "SYNTHETIC" in d.meta["description"]
    assert SHIPPED.stat().st_size < 2e6
    regen = synthetic.make_synthetic(duration=60)  # same defaults, same seed
    # the file stores 4 significant digits: a regeneration may flip the last stored digit of a
    # value that lies on a rounding boundary (integrator round-off), never more
    for a, b in (
        (regen.discharge_pressure, d.discharge_pressure),
        (regen.load_pressure, d.load_pressure),
    ):
        ulp = 10.0 ** (np.floor(np.log10(np.abs(b))) - 3)
        assert np.all(np.abs(a - b) <= ulp * 1.0001)
        assert np.mean(np.abs(a - b) > 0.5 * ulp) < 1e-3  # flipped digits are rare
    np.testing.assert_allclose(regen.flow, d.flow, rtol=1e-9)
