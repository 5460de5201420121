"""A bifurcation diagram with DF predictions and long simulations overlaid."""

import math

import pytest
from helpers import stability_boundary

import lspump
from lspump.errors import LspumpError
from lspump.model.sets import load_set
from lspump.study.bifurcation import bifurcation_study, df_points, simulation_point


def test_df_points_and_simulation_against_the_exact_orbit_scenario2():
    """At K_AG = 1 the DF spool case predicts 43.85 Hz, the simulation and the exact orbit
    47.51 Hz; the simulated x6 range matches the orbit's min/max to 1 %."""
    from lspump.orbits import find_orbit

    p = load_set("thesis-scenario2").params
    d = df_points(p)
    assert [x.case for x in d] == ["spool"]
    assert d[0].frequency_hz == pytest.approx(43.849, abs=5e-3)
    assert d[0].x6_max - d[0].x6_min == pytest.approx(2 * d[0].x6_amplitude)
    sim = simulation_point(p, t_end=4.0)
    assert sim.state == "cycle"
    o = find_orbit(p)
    assert sim.frequency_hz == pytest.approx(o.frequency_hz, rel=2e-3)
    assert sim.x6_max == pytest.approx(o.maximum["x6"], rel=1e-2)
    assert sim.peak_to_peak == pytest.approx(o.amplitude["x6"], rel=1e-2)


def test_bifurcation_study_overlays_and_plot():
    r = bifurcation_study(
        load_set("thesis-scenario2"), "K_AG", 11.7, 12.2, n_overlay=2, t_sim=2.0, max_cycle_points=4
    )
    assert [s.value for s in r.simulations] == [11.7, 12.2]
    # just above the Hopf point the 5 % perturbation decays slowly: after 2 s still a
    # transient at the Hopf frequency, and said so
    s12 = r.simulations[1]
    assert s12.state == "transient" and s12.frequency_hz == pytest.approx(42.2, abs=0.2)
    assert all(d.value in (11.7, 12.2) for d in r.df)
    (h,) = r.continuation.special_points("hopf")
    k_hopf, _ = stability_boundary(lspump.load("thesis-scenario2"), "K_AG", 11.7, 12.2)
    assert h.value == pytest.approx(k_hopf, rel=1e-8)  # a bisection of trim's verdicts
    d = r.to_dict()
    assert set(d) >= {"equilibria", "bifurcations", "cycles", "df_predictions", "simulations"}
    fig = r.plot()
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(lb.startswith("simulation still in transient (2 s") for lb in labels)
    assert "equilibrium (solid stable, dashed unstable)" in labels
    frame = r.to_frame()
    assert "simulation" in set(frame["kind"].dropna())


@pytest.mark.parametrize(
    "kw,needle",
    [
        ({"n_overlay": -1}, "n_overlay"),
        ({"n_overlay": 1.5}, "n_overlay"),
        ({"t_sim": math.nan}, "t_sim"),
        ({"t_sim": 0.01}, "t_sim"),
    ],
)
def test_bifurcation_study_bad_options(kw, needle):
    with pytest.raises(LspumpError, match=needle):
        bifurcation_study(load_set("thesis-scenario2"), "K_AG", 11.0, 12.0, **kw)
