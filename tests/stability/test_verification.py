"""Verification of DF predictions by simulation (Ch. 6) and linear against nonlinear (Ch. 4.2)."""

import pytest

from lspump.model import sets as P
from lspump.solve import operating_point as O
from lspump.stability import describing as D
from lspump.stability import loop as L


def test_verification_confirms_scenario2_spool_prediction():
    from lspump.stability.verification import verify

    G = L.loop_transfer(O.trim(P.load("thesis-scenario2")), "spool")
    v = verify(D.analyze(G, D.saturation_for(G)))
    loop_row, nl_row = v.rows()
    assert loop_row["verdict"] == "confirmed" and nl_row["verdict"] == "confirmed"
    # loop simulation reproduces the DF prediction closely (frequency 0.1 %, amplitude 2 %)
    assert abs(loop_row["frequency_error"]) < 1e-3 and abs(loop_row["amplitude_error"]) < 0.02
    # the nonlinear model: 47.5 Hz (+8 %), amplitude far smaller than predicted
    assert nl_row["measured_hz"] == pytest.approx(47.51, rel=2e-3)


def test_verification_scenario3_actuator_loop_diverges():
    """Thesis Fig. 52 style: a loop whose unstable mode the saturation cannot reach diverges."""
    from lspump.stability.verification import verify

    G = L.loop_transfer(O.trim(P.load("thesis-scenario3")), "actuator")
    v = verify(D.analyze(G, D.saturation_for(G)))
    assert v.loop.diverged and v.nonlinear.sustained
    assert v.nonlinear.frequency_hz == pytest.approx(4.585, rel=0.01)
    assert v.rows()[1]["verdict"] == "oscillation without prediction"


def test_linear_against_nonlinear_ch42(op1):
    """Ch. 4.2's three checks with the exact Jacobian: every state matches (the thesis needed
    hand adjustments of its printed Jacobian)."""
    from lspump.stability.verification import compare_linear_nonlinear

    cmp = compare_linear_nonlinear(op1, t_end=1.0)
    rows = {r["state"]: r for r in cmp.rows()}
    assert all(r["verdict"] == "match" for r in rows.values()), rows
    assert max(r["transient_nrms"] for r in rows.values()) < 1e-3
    assert rows["x7"]["slope_rel_diff"] < 1e-4
