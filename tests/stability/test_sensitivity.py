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


def _critical_log_derivative(p, op, key, rel=1e-5):
    """d lambda_crit / d ln p_key by *central* differences of re-trimmed designs, written here
    (independent of the module's own ``check=True`` differences): both sides must trim on the
    same branch, or the test fails rather than falling back to a one-sided difference."""
    v = float(getattr(p, key))
    lam0 = op.eigenvalues[np.argmax(op.eigenvalues.real + 1e-12 * op.eigenvalues.imag)]
    side = []
    for val in (v * (1 + rel), v * (1 - rel)):
        o = trim(p.replace(**{key: val}), x0=op.state)
        assert o.branch == op.branch, (key, val, o.branch)
        side.append(o.eigenvalues[np.argmin(np.abs(o.eigenvalues - lam0))])
    return (side[0] - side[1]) / (2 * rel)


def _critical_derivative_at_zero(p, op, key):
    """d lambda_crit / d p_key for a parameter whose value is 0 (an extension switched off):
    central differences where its range extends below 0, else the second-order *forward*
    formula (-3 f(0) + 4 f(h) - f(2h)) / 2h, one-sided by necessity and said so here."""
    from lspump.model.parameters import check_key

    typ = check_key(key).metadata["typical"]
    h = 1e-5 * max(abs(typ.lo), abs(typ.hi))
    lam0 = op.eigenvalues[np.argmax(op.eigenvalues.real + 1e-12 * op.eigenvalues.imag)]

    def at(val):
        o = trim(p.replace(**{key: val}), x0=op.state)
        assert o.branch == op.branch, (key, val, o.branch)
        return o.eigenvalues[np.argmin(np.abs(o.eigenvalues - lam0))]

    if typ.lo < 0:
        return (at(h) - at(-h)) / (2 * h)
    return (-3 * lam0 + 4 * at(h) - at(2 * h)) / (2 * h)


@pytest.mark.parametrize("name", ["thesis", "thesis-scenario2"])
def test_exact_sensitivities_match_central_differences(name):
    p = sets.load(name)
    s = eigen_sensitivity(p)
    rows = s.ranking()
    scale = max(abs(r["d_max_real_d_log_p"]) for r in rows)
    fscale = max(abs(r["d_frequency_hz_d_log_p"]) for r in rows)
    dscale = max(abs(r["d_max_real_d_p"]) * max(abs(r["value"]), 1e-300) for r in rows)
    checked, skipped = 0, []
    for r in rows:
        # N: an integer (the number of pistons); Re_critical = 0 selects the other orifice law
        # (the laminar band, equations._phi), so at 0 it is a switch, not a derivative
        if r["key"] in ("N", "Re_critical"):
            skipped.append(r["key"])
            continue
        if r["value"] == 0:  # ln p undefined: the plain derivative instead
            fd = _critical_derivative_at_zero(p, s.op, r["key"])
            exact = r["d_max_real_d_p"]
            assert exact == pytest.approx(fd.real, rel=2e-3, abs=1e-6 * dscale), r["key"]
            checked += 1
            continue
        fd = _critical_log_derivative(p, s.op, r["key"])
        checked += 1
        # central differences, rel step 1e-5: truncation ~1e-10, round-off of the re-trims
        # (Newton to ~1e-12) over 2e-5 ~ 1e-7 relative; 1e-3 leaves room, never hides a sign
        exact = r["d_max_real_d_log_p"]
        assert exact == pytest.approx(fd.real, rel=1e-3, abs=1e-5 * scale), r["key"]
        assert r["d_frequency_hz_d_log_p"] == pytest.approx(
            fd.imag / (2 * math.pi), rel=1e-3, abs=1e-5 * fscale
        ), r["key"]
    assert checked == len(rows) - 2 and sorted(skipped) == ["N", "Re_critical"], skipped
    assert checked >= 50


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
