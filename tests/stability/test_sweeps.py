"""Design sweeps: the stability boundary against independent trims, parsing, errors."""

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model import sets as P
from lspump.solve import operating_point as O
from lspump.stability.sweeps import parse_range, sweep


def test_parse_range_units_and_log():
    k, v = parse_range("margin=18bar:26bar:5")
    assert k == "margin" and v[0] == pytest.approx(1.8e6) and v[-1] == pytest.approx(2.6e6)
    k, v = parse_range("A_o=1e-5:1e-4:3:log")
    assert v[1] == pytest.approx(np.sqrt(1e-9))
    for bad in ("margin", "margn=1:2:3", "margin=1:2", "margin=1:2:x", "margin=1:2:3:lin"):
        with pytest.raises(LspumpError):
            parse_range(bad)


def test_sweep_stability_boundary_matches_direct_trims():
    """The scenario-2 direction: shrinking the control piston destabilises the pump. The sweep's
    verdicts equal independent trims, and the boundary lies between 0.4 and 0.5."""
    base = P.load("thesis")
    res = sweep(base, {"area_factor_control": [0.34, 0.4, 0.5, 1.0]})
    stable = [r["stable"] for r in res.rows]
    direct = [O.trim(base.replace(area_factor_control=a)).stable for a in (0.34, 0.4, 0.5, 1.0)]
    assert stable == direct == [False, False, True, True]
    row34 = res.rows[0]
    assert row34["spool_lc_hz"] == pytest.approx(43.85, rel=2e-3)  # = lspump df scenario 2
    fig = res.plot_root_locus()
    assert fig is not None


def test_sweep_reports_designs_without_equilibrium():
    res = sweep(P.load("thesis"), {"area_factor_bias": [0.5, 1.0]})
    assert res.rows[0]["branch"] == "lower" and res.rows[1]["branch"] == "upper"
    assert "no linear range" in res.rows[0]["note"]
    with pytest.raises(LspumpError, match="at least one"):
        sweep(P.load("thesis"), {})
