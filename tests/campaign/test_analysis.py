"""What a campaign tells, checked against independent numbers: the Wilson interval against
SciPy's, Sobol and RBD-FAST indices of the analytic Ishigami function through the campaign's
own sampling, confusion counts of a hand-made frame, the boundary against direct trims."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binomtest

from lspump.campaign.analysis import (
    boundary,
    confusion_matrices,
    first_order_indices,
    sobol_indices,
    stability_map,
    summarize,
    wilson_interval,
)
from lspump.campaign.evaluate import evaluate_chunk
from lspump.campaign.sampling import design_values
from lspump.campaign.spec import parse_spec
from lspump.solve.operating_point import trim


@pytest.mark.parametrize("k, n", [(0, 10), (5, 10), (10, 10), (3, 2000), (1437, 2000)])
def test_wilson_interval_is_scipys(k, n):
    ref = binomtest(k, n).proportion_ci(0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(ref.low, abs=1e-12) and hi == pytest.approx(ref.high, abs=1e-12)
    assert wilson_interval(0, 0) is None


def _ishigami(X, a=7.0, b=0.1):
    return np.sin(X[:, 0]) + a * np.sin(X[:, 1]) ** 2 + b * X[:, 2] ** 4 * np.sin(X[:, 0])


# analytic indices of the Ishigami function (a = 7, b = 0.1)
_V = 0.5 + 49 / 8 + 0.1 * math.pi**4 / 5 + 0.01 * math.pi**8 / 18
_S1 = [(0.5 * (1 + 0.1 * math.pi**4 / 5) ** 2) / _V, (49 / 8) / _V, 0.0]
_ST = [
    _S1[0] + (0.01 * math.pi**8 * (1 / 18 - 1 / 50)) / _V,
    _S1[1],
    (0.01 * math.pi**8 * (1 / 18 - 1 / 50)) / _V,
]

# three keys whose physical ranges hold the Ishigami box after scaling to [-pi, pi]
_KEYS = (
    "theta = { low = -3.14159265358979, high = 3.14159265358979 }\n"
    "y_p = { low = -0.3, high = 0.3 }\n"
    "x_p = { low = -0.5, high = 0.5 }\n"
)


def _to_box(X):
    return np.column_stack([X[:, 0], X[:, 1] / 0.3 * math.pi, X[:, 2] * 2 * math.pi])


def _frame(spec, Y):
    X = design_values(spec, 0, spec.n_designs)
    df = pd.DataFrame(X, columns=list(spec.keys))
    df["design"] = np.arange(spec.n_designs)
    df["max_real"] = Y(X)
    df["valid"] = True
    df["stable"] = df["max_real"] < 0
    df["eig_status"] = "ok"
    return df


def test_sobol_indices_of_ishigami_through_the_campaign_design():
    """The Saltelli design of the campaign (keys scaled to [-pi, pi]) and SALib's estimator
    recover the analytic first-order and total indices."""
    s = parse_spec(f'[campaign]\nsampler = "saltelli"\nn = 4096\nseed = 3\n[vary]\n{_KEYS}')
    (res,) = sobol_indices(_frame(s, lambda X: _ishigami(_to_box(X))), s)
    assert res.keys == ("theta", "y_p", "x_p")
    assert res.S1 == pytest.approx(_S1, abs=0.03)
    assert res.ST == pytest.approx(_ST, abs=0.03)
    assert all(c < 0.1 for c in res.S1_conf)


def test_first_order_indices_of_ishigami_from_a_latin_hypercube():
    s = parse_spec(f'[campaign]\nsampler = "lhs"\nn = 4000\nseed = 3\n[vary]\n{_KEYS}')
    (res,) = first_order_indices(_frame(s, lambda X: _ishigami(_to_box(X))), s)
    assert res.S1 == pytest.approx(_S1, abs=0.05)


def test_indices_refuse_what_they_cannot_estimate():
    s = parse_spec(f'[campaign]\nsampler = "lhs"\nn = 40\n[vary]\n{_KEYS}')
    from lspump.errors import LspumpError

    with pytest.raises(LspumpError, match="Saltelli design"):
        sobol_indices(_frame(s, lambda X: _ishigami(_to_box(X))), s)
    s2 = parse_spec(f'[campaign]\nsampler = "saltelli"\nn = 8\n[vary]\n{_KEYS}')
    df = _frame(s2, lambda X: _ishigami(_to_box(X)))
    df.loc[3, "max_real"] = np.nan
    (res,) = sobol_indices(df, s2)
    assert "1 design(s) have no max_real" in res.error
    with pytest.raises(LspumpError, match="every design"):
        sobol_indices(df.iloc[:10], s2)


def test_confusion_matrices_count_a_hand_made_frame():
    s = parse_spec(
        f'[campaign]\nsampler = "lhs"\nn = 8\nlevels = ["eig", "df", "sim"]\n[vary]\n{_KEYS}'
    )
    df = pd.DataFrame(
        {
            "valid": [True] * 7 + [False],
            "stable": [True, True, False, False, True, False, None, None],
            "df_done": [True] * 8,
            "df_actuator_limit_cycle": [False, True, True, False, False, True, False, False],
            "df_spool_limit_cycle": [False] * 8,
            "df_limit_cycle": [False, True, True, False, False, True, False, False],
            "sim_done": [True, True, True, True, True, True, False, True],
            "sim_status": ["ok", "ok", "ok", "ok", "failed: x", "ok", None, "ok"],
            "sim_hunts": [False, False, True, True, None, True, None, True],
        }
    )
    cm = {(c.predictor, c.truth): c for c in confusion_matrices(df, s)}
    e = cm[("eigenvalues", "simulation")]  # rows 0, 1, 2, 3, 5 (4 failed, 6 no sim, 7 invalid)
    assert (e.tp, e.fp, e.fn, e.tn, e.n) == (3, 0, 0, 2, 5)
    a = cm[("df_actuator", "simulation")]
    assert (a.tp, a.fp, a.fn, a.tn) == (2, 1, 1, 1)
    assert a.accuracy == pytest.approx(3 / 5)
    sp = cm[("df_spool", "simulation")]
    assert (sp.tp, sp.fn, sp.true_positive_rate) == (0, 3, 0.0)
    summ = summarize(df.assign(eig_status="ok", max_real=0.0, critical_hz=1.0), s)
    assert summ.n_analysed == 7 and summ.n_unstable == 4  # row 6: stable unknown
    assert summ.sim_hunts is not None and (summ.sim_hunts.n, summ.sim_hunts.count) == (5, 3)


def test_boundary_on_a_grid_is_where_direct_trims_change_verdict():
    """K_AG x area_factor_control on the thesis pump: the margin's zero contour on the grid.
    Independent check: at every boundary point, direct trims one grid step below and above in
    area_factor_control are unstable and stable (a bigger control piston stabilises, Ch. 6),
    and at most points the margin there is small (it is a max over modes, with kinks)."""
    s = parse_spec(
        '[campaign]\nparams = "thesis"\nsampler = "grid"\n[vary]\n'
        'K_AG = { low = 1, high = 30, n = 9, scale = "log" }\n'
        "area_factor_control = { low = 0.25, high = 0.7, n = 10 }\n"
    )
    df = evaluate_chunk(s, 0).to_pandas()
    m = stability_map(df, s, "K_AG", "area_factor_control")
    assert m["count"].sum() == 90 and (m["count"] == 1).all()
    lines = boundary(m)
    assert lines, "the grid crosses the boundary"
    step = 0.05
    pts = np.vstack(lines)
    margins = []
    for kag, afc in pts:
        lo = trim(s.base.replace(K_AG=float(kag), area_factor_control=float(afc) - step))
        hi = trim(s.base.replace(K_AG=float(kag), area_factor_control=float(afc) + step))
        assert not lo.stable and hi.stable, (kag, afc)
        margins.append(
            trim(
                s.base.replace(K_AG=float(kag), area_factor_control=float(afc))
            ).eigenvalues.real.max()
        )
    assert np.median(np.abs(margins)) < 0.02 * np.ptp(df["max_real"])
    # a random projection: the fraction's 0.5 contour lies between the stable and unstable
    s2 = parse_spec(
        '[campaign]\nparams = "thesis"\nsampler = "sobol"\nn = 256\nseed = 2\n'
        '[vary]\nK_AG = { low = 1, high = 30, scale = "log" }\n'
        "area_factor_control = { low = 0.25, high = 0.7 }\n"
    )
    df2 = evaluate_chunk(s2, 0).to_pandas()
    m2 = stability_map(df2, s2, "K_AG", "area_factor_control", bins=8)
    fr = m2["fraction_unstable"]
    assert np.nanmax(fr) == 1.0 and np.nanmin(fr) == 0.0 and boundary(m2)
