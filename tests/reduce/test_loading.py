"""The reduction results load back from what they save (lspump.results protocol): exact
arrays (NaN where a quantity does not exist), the typed records (Equilibrium, Locus,
Crossing, RouthCheck), documents missing optional parts, and damaged documents refused with
an error naming the result type."""

import dataclasses
import json
import math

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.io import json_text
from lspump.model.sets import load_set
from lspump.reduce.phase_plane import Equilibrium, PhasePlane, phase_plane
from lspump.reduce.rlocus import Crossing, Locus, RootLocus, root_locus
from lspump.reduce.routh import CheckPoint, RouthCheck, RouthHurwitz, routh_hurwitz
from lspump.reduce.study import NonlinearReduction, compare_reduction
from lspump.results import result_from_dict


def _json(r, **kw):
    """The document as a file holds it (the one JSON writer: non-finite numbers null)."""
    return json.loads(json_text(r.to_dict(**kw)))


@pytest.fixture(scope="module")
def plane():
    return phase_plane(load_set("thesis-scenario2"), n_grid=5, n_null=11, t_full=0.1)


@pytest.fixture(scope="module")
def routh():
    return routh_hurwitz(load_set("thesis-scenario2"), "area_factor_control", 2)


def test_phase_plane_arrays_and_equilibria_load_back_exactly(plane):
    back = PhasePlane.from_dict(_json(plane))
    for name in ("grid_x", "grid_y", "field_x", "field_y", "null_fx", "full_trajectory"):
        a, b = getattr(plane, name), getattr(back, name)
        assert a.dtype == b.dtype and a.shape == b.shape
        # bit for bit, NaN (no quasi-steady state) where the original has it
        assert np.array_equal(a.view(np.int64), b.view(np.int64)), name
    (e,) = back.equilibria
    assert isinstance(e, Equilibrium) and e == plane.equilibria[0]
    assert e.type == "stable focus" and e.stable and all(z.real < 0 for z in e.eigenvalues)
    assert back.summary() == plane.summary()


def test_phase_plane_field_with_failed_points_keeps_them_nan(plane):
    """A grid point without quasi-steady states is NaN in the field; the document carries
    it (not as null: as NaN) and the loaded plane counts it as failed like the original."""
    fx = plane.field_x.copy()
    fx[1, 2] = np.nan
    pp = dataclasses.replace(plane, field_x=fx)
    d = _json(pp)
    assert d["grid"]["failed"] == 1
    back = PhasePlane.from_dict(d)
    assert np.isnan(back.field_x[1, 2]) and np.isfinite(back.field_x).sum() == fx.size - 1
    assert back.to_dict()["grid"]["failed"] == 1


def test_equilibrium_record_round_trip_and_layout():
    e = Equilibrium((1.5e7, 0.01), "unstable focus", False, (0.5 + 300j, 0.5 - 300j))
    d = json.loads(json.dumps(e.to_dict()))
    assert d == {
        "state": [1.5e7, 0.01],
        "type": "unstable focus",
        "stable": False,
        "eigenvalues": [[0.5, 300.0], [0.5, -300.0]],
    }
    assert Equilibrium.from_dict(d) == e


def _locus_with_a_gap():
    """Three values, the middle one without equilibrium (a NaN row)."""
    E = np.array(
        [[-1 + 5j, -1 - 5j, -30], [np.nan, np.nan, np.nan], [2 + 6j, 2 - 6j, -31]], dtype=complex
    )
    c = Crossing(1.5, 0.0, 5.5, 5.5 / (2 * math.pi), "destabilising", True, "hopf", 0, True)
    return Locus(
        "K_AG",
        "-",
        np.array([1.0, 2.0, 3.0]),
        E,
        np.array([True, False, True]),
        0,
        (c,),
        0.97,
        2,
        ("upper", None, "upper"),
    )


def test_locus_gap_is_null_in_the_document_and_nan_back():
    loc = _locus_with_a_gap()
    d = json.loads(json.dumps(loc.to_dict()))
    assert d["eigenvalues"][1] == [None, None, None] and d["stable"] == [True, None, False]
    assert d["critical_mode"][1] is None and d["branch"] == ["upper", None, "upper"]
    back = Locus.from_dict(d)
    assert np.isnan(back.eigenvalues[1]).all() and list(back.ok) == [True, False, True]
    np.testing.assert_array_equal(back.eigenvalues[[0, 2]], loc.eigenvalues[[0, 2]])
    assert back.crossings == loc.crossings and back.branches == loc.branches
    rl, rb = RootLocus("s", [loc]), RootLocus.from_dict({"parameter_set": "s", "loci": [d]})
    assert rb.summary() == rl.summary()
    f, fb = rl.to_frame(), rb.to_frame()
    assert f.equals(fb) and f["critical re [rad/s]"].isna().tolist() == [False, True, False]


def test_crossing_optional_fields_default_and_null_is_nan():
    """A crossing written before ``continuous``/``kind``/``mode``/``critical`` existed loads
    as a continuous Hopf crossing of the critical mode; a null number is NaN."""
    c = Crossing.from_dict(
        {"value": 2.0, "real": 0.0, "imag": None, "frequency_hz": None, "direction": "stabilising"}
    )
    assert c.continuous and c.kind == "hopf" and c.critical and c.mode == 0
    assert math.isnan(c.imag) and math.isnan(c.frequency_hz)


def test_root_locus_of_the_model_loads_back():
    rl = result_from_dict(_json(root_locus(load_set("thesis"), {"K_SVA": (1e-7, 1e-6, 5)})))
    assert isinstance(rl, RootLocus)
    (loc,) = rl.loci
    (c,) = loc.crossings
    # docs: the supercritical Hopf point of K_SVA on the thesis design
    assert c.value == pytest.approx(4.072e-7, rel=1e-3) and c.kind == "hopf"
    assert loc.critical[-1].real < 0 < loc.critical[0].real


def test_routh_expressions_load_back_exact(routh):
    back = RouthHurwitz.from_dict(_json(routh))
    assert back.coefficients == routh.coefficients  # exact rationals, not rounded text
    assert back.first_column == routh.first_column and back.entries == routh.entries
    np.testing.assert_array_equal(back.coefficients_at(), routh.coefficients_at())
    v = {"area_factor_control": 0.6}
    assert back.stable_at(v) == routh.stable_at(v)
    assert back.check is None and back.to_dict()["check"] is None


def test_routh_check_points_with_and_without_equilibrium():
    """No equilibrium: every entry but the values is None; an infinite root error (root sets
    of different sizes) is written as null and reads back as infinite."""
    pts = (
        CheckPoint({"K_AG": 1.0}),
        CheckPoint({"K_AG": 2.0}, True, -3.0, True, True, math.inf, False),
        CheckPoint({"K_AG": 3.0}, False, 4.0, False, True, 1e-12, True),
    )
    chk = RouthCheck(pts, 2, 0, 0, 1, 1, 1e-12, {"K_AG": (1.0, 2.0, 3.0)})
    d = json.loads(json_text(chk.to_dict()))
    assert d["n_points"] == 3 and d["points"][1]["root_error"] is None
    back = RouthCheck.from_dict(d)
    assert back == chk and back.points[0].max_real is None and back.points[1].root_error == math.inf


def test_routh_with_its_grid_check_loads_back(routh):
    rh = dataclasses.replace(routh, check=None)
    chk = rh.run_check(n=3)
    back = result_from_dict(_json(rh))
    assert back.check == chk and back.summary() == rh.summary()
    assert back.to_frame().equals(rh.to_frame())
    assert chk.agree + chk.disagree + chk.boundary + chk.no_equilibrium == 3


def test_routh_document_without_expressions_or_with_code_is_refused(routh):
    d = _json(routh)
    no_sym = {k: v for k, v in d.items() if k != "symbolic"}
    with pytest.raises(LspumpError, match="RouthHurwitz document without its exact"):
        result_from_dict(no_sym)
    bad = json.loads(json.dumps(d))
    bad["symbolic"]["coefficients"][0] = "__import__('os').getcwd()"
    with pytest.raises(LspumpError, match="RouthHurwitz document: coefficient b0 is not an exact"):
        result_from_dict(bad)


@pytest.mark.parametrize("cls_name", ["PhasePlane", "RouthHurwitz"])
def test_damaged_document_names_the_type(plane, routh, cls_name):
    r = {"PhasePlane": plane, "RouthHurwitz": routh}[cls_name]
    d = _json(r)
    d["fields"].pop("parameter_set")
    with pytest.raises(LspumpError, match=cls_name):
        result_from_dict(d)


def test_locus_with_wrong_shape_is_refused():
    d = _locus_with_a_gap().to_dict()
    d["eigenvalues"] = d["eigenvalues"][:2]
    with pytest.raises(LspumpError, match="RootLocus document"):
        result_from_dict({"result_type": "RootLocus", "parameter_set": "s", "loci": [d]})


def test_nonlinear_reduction_with_and_without_its_runs():
    r = compare_reduction(
        (2,),
        scenarios=("thesis-scenario2",),
        t_step=0.05,
        t_osc=0.1,
        t_measure=0.05,
        dt_save=1e-3,
    )
    back = result_from_dict(_json(r))
    assert isinstance(back, NonlinearReduction) and back.rows == r.rows
    assert sorted(back.runs) == sorted(r.runs)
    np.testing.assert_array_equal(back.runs[("thesis", 2)].x, r.runs[("thesis", 2)].x)
    assert set(back.plot()) == set(r.plot()) == {"step", "thesis-scenario2"}
    # the CLI's report (no runs) loads back without its plots
    lite = NonlinearReduction.from_dict(_json(r, series=False))
    assert lite.rows == r.rows and lite.runs == {} and lite.plot() == {}
    assert lite.summary() == r.summary() and lite.error(2) == r.error(2)


def test_plot_without_a_check_leaves_the_result_unchanged(routh):
    """The figure of a result without its grid check runs the default check on a copy: the
    document (and a loaded copy's) stays the same."""
    rh = dataclasses.replace(routh, check=None)
    before = _json(rh)
    fig = rh.plot()
    assert rh.check is None and _json(rh) == before
    assert len(fig.axes[0].lines) >= 2  # the check's points were drawn
