"""The test-bed simulation driven by the measured load pressure; the margin droop."""

from __future__ import annotations

import pytest

from lspump.errors import LspumpError
from lspump.model.sets import load
from lspump.testbed import data, simulation, synthetic

SHIPPED = synthetic.synthetic_path()


def test_simulate_test_uses_simulate_and_model_droop():
    """simulate_test runs lspump.simulate.simulate on the data grid (progress passed through);
    the margin droop comes from the model's ls_droop: table2 at ~20 MPa load regulates about
    3.09 MPa without droop and about 2.60 MPa with ls_droop = 0.07 (Ch. 4.1's 2.6 MPa)."""
    d = data.load_test_data(SHIPPED).slice(28.0, 30.0)  # the 20 MPa plateau
    fracs = []
    p = load("table2")
    s0 = simulation.simulate_test(p, d, chunks=4, progress=fracs.append)
    assert fracs == pytest.approx([0.25, 0.5, 0.75, 1.0])
    assert s0.t.size == d.n and s0.info["steps"] > 0 and s0.info["rtol"] == 1e-4
    s1 = simulation.simulate_test(p.replace(ls_droop=0.07), d)
    m0, m1 = s0.margin[1000:].mean(), s1.margin[1000:].mean()
    assert m0 == pytest.approx(3.09e6, abs=0.03e6)
    assert m1 == pytest.approx(2.60e6, abs=0.03e6)
    with pytest.raises(LspumpError, match="Nyquist"):
        simulation.simulate_test(p, d, input_filter_hz=600.0)
