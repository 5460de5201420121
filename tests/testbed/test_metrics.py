"""Eq. 25 RMSE per 2001-point set, the I/D split, Table 3, validation against the synthetic run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lspump.model.sets import load
from lspump.testbed import data, metrics, synthetic

SHIPPED = synthetic.synthetic_path()


def test_rmse_hand_computed():
    # errors 1, -1, 2, 0 -> sqrt((1 + 1 + 4 + 0) / 4) = sqrt(1.5)
    assert metrics.rmse([1, 2, 3, 4], [0, 3, 1, 4]) == pytest.approx(np.sqrt(1.5), rel=1e-15)


def test_sets_of_2001_points_and_phases():
    n = 60001  # 60 s at 1 kHz
    b = metrics.segment_bounds(n)
    assert len(b) == 30 and all(hi - lo == 2001 for lo, hi in b)
    assert b[1][0] == 2000 and b[-1][1] == n  # neighbours share the boundary sample
    ph = metrics.phases(len(b))
    assert ph[:15] == ["I"] * 15 and ph[15:] == ["D"] * 15
    # per-set RMSE on a tiny case: sets of 3 points over 7 samples -> 3 sets
    w = np.array([0, 0, 0, 0, 0, 0, 0.0])
    w_hat = np.array([3, 0, 0, 0, 3, 3, 3.0])
    r = metrics.set_rmse(w, w_hat, set_points=3)  # sets [0:3], [2:5], [4:7]
    np.testing.assert_allclose(r, [np.sqrt(3), np.sqrt(3), 3.0])
    s = metrics.summarize(r, metrics.phases(3))  # odd: middle set counts as I
    assert s["I"] == {
        "mean": pytest.approx(np.sqrt(3)),
        "max": pytest.approx(np.sqrt(3)),
        "min": pytest.approx(np.sqrt(3)),
    }
    assert s["D"]["mean"] == 3.0


def test_validate_true_params_hit_noise_floor():
    """With the true parameters the RMSE of each set is the 45 kPa measurement noise (plus the
    input-filter error); with table2 (beta 2.8 GPa, no droop) the high-pressure sets are worse."""
    d = data.load_test_data(SHIPPED).slice(20.0, 36.0)  # 8 sets across the top of the profile
    true = metrics.validate(synthetic.synthetic_true_params(), d)
    assert true.rmse_sets.size == 8
    assert np.all((true.rmse_sets > 40e3) & (true.rmse_sets < 55e3)), true.rmse_sets
    t2 = metrics.validate(load("table2"), d)
    assert t2.rmse_summary()["I"]["max"] > 150e3  # the Ch. 4.1 offset above 13 MPa
    js = json.loads(t2.to_json())
    assert [s["phase"] for s in js["sets"]] == ["I"] * 4 + ["D"] * 4
    assert js["summary"]["D"]["max"] == pytest.approx(max(t2.rmse_sets[4:]))
    f, ad, am = t2.fft(3)
    assert f.size == ad.size == am.size == 1001
    assert len(t2.to_frame()) == 8
