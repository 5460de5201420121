"""Phase plane of the order-2 reduction (lspump.reduce.phase_plane): the vector field against
the reduction's own right-hand side, the nullclines pass through the equilibrium, the
equilibrium's type against its eigenvalues, the limit cycle against an independent longer
simulation, the full model's trajectory projected."""

import json

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model.sets import load_set
from lspump.reduce.nonlinear import singular_perturbation
from lspump.reduce.phase_plane import classify, phase_plane


def test_classify():
    assert classify(np.array([-1 + 2j, -1 - 2j])) == "stable focus"
    assert classify(np.array([1 + 2j, 1 - 2j])) == "unstable focus"
    assert classify(np.array([-1.0, 2.0])) == "saddle"
    assert classify(np.array([-1.0, -2.0])) == "stable node"
    assert classify(np.array([1.0, 2.0])) == "unstable node"


def test_scenario_2_stable_focus_and_the_full_models_hunting():
    ps = load_set("thesis-scenario2")
    pp = phase_plane(ps, n_grid=9, n_null=21, t_full=0.6)
    (eq,) = pp.equilibria
    assert eq.type == "stable focus" and eq.stable
    red = singular_perturbation(ps, 2)
    np.testing.assert_allclose(np.real(eq.eigenvalues).max(), red.eigenvalues.real.max())
    # the vector field is the reduction's right-hand side
    i, j = 3, 5
    f = red.rhs(np.array([pp.grid_x[i, j], pp.grid_y[i, j]]))
    np.testing.assert_allclose([pp.field_x[i, j], pp.field_y[i, j]], f, rtol=1e-8)
    # both nullclines change sign around the equilibrium
    assert np.nanmin(pp.null_fx) < 0 < np.nanmax(pp.null_fx)
    assert np.nanmin(pp.null_fy) < 0 < np.nanmax(pp.null_fy)
    assert pp.cycle is None  # the second-order model loses the hunting
    assert pp.full_frequency_hz == pytest.approx(47.5, abs=0.5)
    assert pp.full_p2p["x6"] > 0.015  # the full model hunts, ~21 mm
    d = json.loads(pp.to_json())
    assert d["limit_cycle"] is None and d["equilibria"][0]["type"] == "stable focus"
    assert pp.plot().axes and "stable focus" in pp.summary() and len(pp.to_frame()) == 81


@pytest.mark.slow
def test_scenario_3_limit_cycle_of_the_reduction():
    """The order-2 reduction of scenario 3 has an unstable focus surrounded by a limit cycle;
    the cycle's frequency agrees with the reduction's own longer simulation."""
    ps = load_set("thesis-scenario3")
    pp = phase_plane(ps, n_grid=7, n_null=15, t_full=0.8, t_reduced=2.0)
    assert pp.equilibria[0].type == "unstable focus"
    assert pp.cycle is not None and pp.cycle_frequency_hz > 0
    red = singular_perturbation(ps, 2)
    x0 = red._op.state.copy()
    x0[5] += 0.05 * ps.params.y_max
    from lspump.signals import dominant_frequency

    r = red.simulate(t_end=3.0, x0=x0, dt_save=2e-4)
    m = r.t > 2.0
    assert dominant_frequency(r.t[m], r.x[m, 5]) == pytest.approx(pp.cycle_frequency_hz, rel=0.02)
    assert np.ptp(r.x[m, 5]) == pytest.approx(pp.cycle_p2p["x6"], rel=0.02)


def test_bad_input():
    with pytest.raises(LspumpError, match=r"n_grid must be a whole number in \[5, 81\], got 2"):
        phase_plane(load_set("thesis"), n_grid=2)


def test_solver_messages_are_not_printed(capfd):
    """A hard start (a large kick) makes IDAS restart with its recoverable-error messages:
    library code prints nothing, neither through Python's streams nor on the file
    descriptors."""
    from lspump.model.sets import load_set
    from lspump.reduce import phase_plane

    phase_plane(load_set("thesis-scenario2"), n_grid=5, t_full=0.2, kick=1.0)
    out, err = capfd.readouterr()
    assert out == "" and err == "", (out[:300], err[:300])


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"n_grid": 5.5}, r"n_grid must be a whole number in \[5, 81\], got 5.5"),
        ({"n_grid": "7"}, r"n_grid must be a whole number in \[5, 81\], got '7'"),
        ({"n_grid": None}, r"n_grid must be a whole number in \[5, 81\], got None"),
        ({"n_null": 3}, r"n_null must be a whole number in \[11, 201\], got 3"),
        ({"cycle_rtol": -1}, r"cycle_rtol must be a number in \(0, 1\]"),
        ({"t_full": 0}, "t_full"),
        ({"kick": 2.0}, r"kick must be a number in \[-1, 1\] \[y_max\], got 2.0"),
        ({"dt_save": float("nan")}, "dt_save"),
        ({"progress": 5}, "progress must be a callable"),
    ],
)
def test_bad_arguments_are_named(kw, message):
    from lspump.errors import LspumpError
    from lspump.model.sets import load_set
    from lspump.reduce import phase_plane

    with pytest.raises(LspumpError, match=message):
        phase_plane(load_set("thesis-scenario2"), **kw)
