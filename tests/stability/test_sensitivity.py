"""Exact eigenvalue sensitivities (implicit-function theorem on the model's AD derivatives)
against central finite differences of re-trimmed designs, for every parameter."""

import math

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model import sets
from lspump.solve.operating_point import trim
from lspump.stability.sensitivity import (
    PARAMETER_KEYS,
    _functions,
    eigen_sensitivity,
)


@pytest.mark.parametrize("name", ["thesis", "thesis-scenario2"])
def test_exact_sensitivities_match_finite_differences(name):
    s = eigen_sensitivity(sets.load_set(name), check=True)
    scale = max(abs(r["d_max_real_d_log_p"]) for r in s.ranking())
    fscale = max(abs(r["d_frequency_hz_d_log_p"]) for r in s.ranking())
    checked = 0
    for r in s.ranking():
        if r["fd_d_max_real_d_log_p"] is None:
            assert r["key"] == "N" or r["value"] == 0
            continue
        checked += 1
        assert r["d_max_real_d_log_p"] == pytest.approx(
            r["fd_d_max_real_d_log_p"], rel=1e-3, abs=1e-5 * scale
        ), r["key"]
        assert r["d_frequency_hz_d_log_p"] == pytest.approx(
            r["fd_d_frequency_hz_d_log_p"], rel=1e-3, abs=1e-5 * fscale
        ), r["key"]
    assert checked >= 40


def test_every_eigenvalue_and_the_operating_point_move_as_finite_differences_say():
    p = sets.load("thesis")
    s = eigen_sensitivity(p, keys=["K_AG", "d", "V_c", "A_o", "margin"])
    op = s.op
    for j, k in enumerate(s.keys):
        v = getattr(p, k)
        h = 1e-5 * v
        a, b = (
            trim(p.replace(**{k: v + h}), x0=op.state),
            trim(p.replace(**{k: v - h}), x0=op.state),
        )
        dx = (a.state - b.state) / (2 * h)
        tol = 1e-4 * np.abs(dx) + 1e-8 * model.state_scale(p) / v  # V_c: dx = 0 (a volume)
        assert np.all(np.abs(s.d_state[:, j] - dx) <= tol), k
        for i, lam in enumerate(op.eigenvalues):
            la = a.eigenvalues[np.argmin(np.abs(a.eigenvalues - lam))]
            lb = b.eigenvalues[np.argmin(np.abs(b.eigenvalues - lam))]
            fd = (la - lb) / (2 * h)
            assert abs(s.d_eig[i, j] - fd) <= 1e-3 * abs(fd) + 1e-6 * abs(lam) / v, (k, lam)


@pytest.mark.parametrize("name", sorted(sets.list_sets()))
def test_symbolic_constants_are_the_models(name):
    """The derived constants written symbolically for AD equal model.constants for every set
    (so a change of the model's constants cannot silently leave the sensitivities behind)."""
    p = sets.load(name)
    _, C = _functions(p.load_model)
    th = np.array([getattr(p, k) for k in PARAMETER_KEYS])
    assert np.allclose(np.asarray(C(th)).ravel(), model.constants(p), rtol=1e-13, atol=0)


def test_ranking_contract_and_chapter_8_parameters():
    s = eigen_sensitivity(sets.load_set("thesis-scenario2"))
    rows = s.ranking()
    assert [r["key"] for r in rows][:1] == ["d_control"]
    mags = [abs(r["d_max_real_d_log_p"]) for r in rows if r["value"] != 0]
    assert mags == sorted(mags, reverse=True)
    keys = {r["key"] for r in rows}
    assert {"d", "k_spool", "k_1", "A_o", "K_SVA", "V_c", "V_pd", "V_L", "K_AG", "K_SV"} <= keys
    assert set(rows[0]) >= {
        "key",
        "d_max_real_d_log_p",
        "d_frequency_hz_d_log_p",
        "value",
        "unit",
        "d_damping_d_log_p",
        "d_max_real_d_p",
    }
    lam = s.critical_eigenvalue
    assert lam.real == s.op.eigenvalues.real.max() and lam.imag > 0
    d = s.to_dict()
    assert d["critical_mode"]["frequency_hz"] == pytest.approx(lam.imag / (2 * math.pi))
    assert len(d["ranking"]) == len(PARAMETER_KEYS)
    # a relative change of K_AG is what the sweep sees: larger damping stabilises
    kag = next(r for r in rows if r["key"] == "K_AG")
    assert kag["d_max_real_d_log_p"] < 0
    # P_tank is 0: its per-unit derivative is what is left
    pt = next(r for r in rows if r["key"] == "P_tank")
    assert pt["d_max_real_d_log_p"] == 0 and rows[-1]["value"] == 0
    assert s.matrix().shape == (8, len(PARAMETER_KEYS))
    assert s.plot() is not None and "critical mode" in s.summary()


def test_bad_inputs():
    p = sets.load("thesis")
    with pytest.raises(LspumpError, match="unknown parameter 'bogus'"):
        eigen_sensitivity(p, keys=["bogus"])
    with pytest.raises(LspumpError, match="not a numeric parameter"):
        eigen_sensitivity(p, keys=["load_model"])
    with pytest.raises(LspumpError, match="non-empty list"):
        eigen_sensitivity(p, keys="K_AG")
    with pytest.raises(LspumpError, match="rel_step"):
        eigen_sensitivity(p, rel_step=0.5)
    with pytest.raises(LspumpError, match="must be lspump Parameters"):
        eigen_sensitivity("thesis")
    with pytest.raises(LspumpError, match="OperatingPoint"):
        eigen_sensitivity(p, op="x")
