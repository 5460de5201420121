"""Linear reduction of G(s) (lspump.reduce.linear): Glover's error bounds, the H-infinity
error against an independent dense frequency grid, the stable/antistable split, modal
truncation keeping the slow poles exactly, bad input."""

import numpy as np
import pytest

from lspump.errors import LspumpError, LspumpTypeError
from lspump.model.sets import load_set
from lspump.reduce.linear import (
    hankel_singular_values,
    reduce_linear,
    reduce_loop,
    stable_unstable_split,
)
from lspump.solve.operating_point import trim
from lspump.stability.loop import loop_transfer


@pytest.fixture(scope="module")
def loops():
    out = {}
    for s in ("thesis", "thesis-scenario2"):
        op = trim(load_set(s))
        for case in ("spool", "actuator"):
            out[(s, case)] = loop_transfer(op, case)
    return out


def _dense_error(G, Gr):
    """sup |G - G_r| and sup |G| on 40 000 log-spaced frequencies (no refinement)."""
    w = np.geomspace(1e-2, 1e6, 40000)
    return np.max(np.abs(G.freqresp(w) - Gr.freqresp(w))), np.max(np.abs(G.freqresp(w)))


@pytest.mark.parametrize(
    "key",
    [
        ("thesis", "spool"),
        ("thesis", "actuator"),
        ("thesis-scenario2", "spool"),
        ("thesis-scenario2", "actuator"),
    ],
)
@pytest.mark.parametrize("order", [4, 6])
def test_balanced_hinf_error_within_glover_bounds_and_grid(loops, key, order):
    G = loops[key]
    red = reduce_loop(G, order, "balanced", df=False)
    hsv = red.hsv
    ns_keep = order - red.n_unstable
    # Glover: sigma_{r+1} <= ||G - G_r|| <= 2 sum_{i>r} sigma_i
    assert red.hinf_abs >= hsv[ns_keep] * (1 - 1e-6)
    assert red.hinf_abs <= red.bound * (1 + 1e-6)
    # an independent dense grid never finds a larger error than the refined peak
    e_grid, g_grid = _dense_error(G, red.G_r)
    assert e_grid <= red.hinf_abs * (1 + 1e-6)
    assert e_grid >= 0.98 * red.hinf_abs
    assert red.hinf_rel == pytest.approx(red.hinf_abs / g_grid, rel=2e-2)
    # the unstable poles are kept exactly
    up = np.sort_complex(G.poles[G.poles.real >= 0])
    upr = np.sort_complex(red.G_r.poles[red.G_r.poles.real >= 0])
    np.testing.assert_allclose(upr, up, rtol=1e-8)


def test_split_is_exact(loops):
    G = loops[("thesis-scenario2", "spool")]
    A, B, C = (np.asarray(getattr(G.ss, k), float) for k in "ABC")
    (As, Bs, Cs), (Au, Bu, Cu) = stable_unstable_split(A, B, C)
    assert np.all(np.linalg.eigvals(As).real < 0) and np.all(np.linalg.eigvals(Au).real >= 0)
    for s in (1j * 3.0, 1j * 270.0, 1j * 5000.0, 10.0 + 1j):
        g = (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B))[0, 0]
        gs = (Cs @ np.linalg.solve(s * np.eye(As.shape[0]) - As, Bs))[0, 0]
        gu = (Cu @ np.linalg.solve(s * np.eye(Au.shape[0]) - Au, Bu))[0, 0]
        assert abs(gs + gu - g) <= 1e-9 * abs(g)
    hsv = hankel_singular_values(G)
    assert hsv.size == As.shape[0] and np.all(np.diff(hsv) <= 0) and hsv[-1] > 0


def test_modal_keeps_slow_poles_and_drops_the_spool_pair(loops):
    G = loops[("thesis", "spool")]
    red = reduce_loop(G, 6, "modal", df=False)
    assert np.all(np.abs(red.dropped_poles.imag) > 4000)  # the spool pair ~5040 rad/s
    kept = np.sort_complex(red.G_r.poles)
    full = np.sort_complex(G.poles[np.abs(G.poles) < 4000])
    np.testing.assert_allclose(kept, full, rtol=1e-8)
    e_grid, _ = _dense_error(G, red.G_r)
    assert e_grid <= red.hinf_abs * (1 + 1e-6)


def test_df_prediction_of_scenario_2():
    """Order 6 keeps scenario 2's spool-case DF limit cycle; order 2 loses it."""
    r6 = reduce_linear(load_set("thesis-scenario2"), 6, "balanced")
    e = r6.df_error
    assert e.predicted_full and e.predicted_reduced and e.verdict_agrees
    assert abs(e.frequency_rel) < 1e-3 and abs(e.amplitude_rel) < 1e-2
    r2 = reduce_linear(load_set("thesis-scenario2"), 2, "balanced")
    assert not r2.df_error.verdict_agrees
    d = r6.to_dict()
    assert {"order", "method", "eigenvalues", "hankel_singular_values", "error"} <= set(d)
    assert d["error"]["hinf_rel"] == r6.hinf_rel and len(d["eigenvalues"]) == 6
    assert r6.plot().axes and "balanced truncation" in r6.summary()
    assert len(r6.to_frame()) > 100


def test_bad_input(loops):
    G = loops[("thesis-scenario2", "actuator")]
    with pytest.raises(LspumpError, match=r"order must be a whole number in \[1, 8\], got 9"):
        reduce_loop(G, 9)
    with pytest.raises(
        LspumpError, match="method must be one of 'balanced', 'modal', got 'hankel'"
    ):
        reduce_loop(G, 4, "hankel")
    with pytest.raises(LspumpError, match="below the 3 unstable poles"):
        reduce_loop(G, 2, "balanced")
    with pytest.raises(LspumpError, match="splits the complex pole pair"):
        reduce_loop(G, 2, "modal")
    with pytest.raises(LspumpTypeError, match="LoopTransfer"):
        reduce_loop("thesis", 2)
    with pytest.raises(LspumpError, match="case must be one of"):
        reduce_linear(load_set("thesis"), 2, case="pump")
