"""Root loci with eigenvector mode tracking (lspump.reduce.rlocus): the tracked critical mode
against a fine-step reference, the crossings against the eigenvalues either side and the
known Hopf points (K_SVA, docs/future-work.md), tracking through a crossing of two modes'
real parts where sorting would swap them, bad input."""

import json

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model.sets import load_set
from lspump.reduce.rlocus import mode_match, root_locus, track_modes
from lspump.solve.operating_point import trim


def test_tracked_mode_matches_fine_step_reference():
    """21 values with eigenvector matching give the same critical mode as 401 values with
    nearest-eigenvalue continuation (a step so small that the nearest eigenvalue is the same
    mode)."""
    ps = load_set("thesis-scenario2")
    coarse = root_locus(ps, {"area_factor_control": (0.2, 1.0, 21)})
    fine = root_locus(ps, {"area_factor_control": (0.2, 1.0, 401)})
    c, f = coarse.loci[0], fine.loci[0]
    # nearest-eigenvalue continuation on the fine grid, from the coarse start
    ev = f.eigenvalues
    ref = [c.critical[0]]
    for row in ev[1:]:
        ref.append(row[np.argmin(np.abs(row - ref[-1]))])
    ref = np.array(ref)
    np.testing.assert_allclose(c.critical, ref[::20], rtol=1e-9)
    # crossing: a stabilising Hopf between the hunting 0.34 and the stable 0.54
    (cr,) = c.crossings
    assert 0.34 < cr.value < 0.54 and cr.direction == "stabilising"
    assert cr.value == pytest.approx(f.crossings[0].value, rel=1e-9)
    for v, sign in ((cr.value * (1 - 1e-6), 1), (cr.value * (1 + 1e-6), -1)):
        lam = np.linalg.eigvals(trim(ps.params.replace(area_factor_control=v)).jacobian())
        k = np.argmin(np.abs(lam - 1j * cr.imag))
        assert np.sign(lam[k].real) == sign
        assert abs(lam[k].imag) == pytest.approx(cr.imag, rel=1e-4)


def test_ksva_hopf_points_and_several_keys_in_one_call():
    rl = root_locus(load_set("thesis"), {"K_SVA": (1e-7, 1e-6, 11), "k_1": (1e3, 1e5, 11)})
    ks, k1 = rl.loci
    (c,) = ks.crossings
    assert c.value == pytest.approx(4.072e-7, rel=1e-3)  # docs: supercritical Hopf
    assert c.frequency_hz == pytest.approx(139.46, rel=1e-3)
    assert c.direction == "stabilising"
    (c1,) = k1.crossings
    assert c1.direction == "destabilising" and 5e4 < c1.value < 1e5
    d = json.loads(rl.to_json())
    assert [lc["key"] for lc in d["loci"]] == ["K_SVA", "k_1"]
    assert d["loci"][0]["crossings"][0]["value"] == c.value
    assert len(d["loci"][0]["critical_mode"]) == 11
    assert rl.plot().axes and "crossing at K_SVA" in rl.summary()
    assert len(rl.to_frame()) == 22


def test_matching_is_not_sorting():
    """Two synthetic modes whose real parts cross: sorting by real part swaps them at the
    crossing, eigenvector matching keeps each on its own (fixed) eigenvector."""
    V = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0].astype(complex)

    def eig_at(v):
        lam = np.array([-1.0 + v, -v, -5.0 + 0j])
        perm = np.argsort(lam.real)  # hand the solver's output over in sorted order
        return lam[perm], V[:, perm]

    E, ok, matches, extra = track_modes(np.linspace(0.0, 1.0, 11), eig_at)
    assert ok.all() and matches.min() > 0.999 and extra == 0
    j = int(np.argmin(np.abs(E[0] - (-1.0))))
    np.testing.assert_allclose(E[:, j].real, -1.0 + np.linspace(0, 1, 11), atol=1e-12)
    perm, worst = mode_match(E[0], V, E[0], V)
    assert worst > 0.999


def test_bad_input():
    ps = load_set("thesis")
    with pytest.raises(LspumpError, match="unknown parameter"):
        root_locus(ps, {"bogus": (1, 2, 3)})
    with pytest.raises(LspumpError, match=r"d n must be a whole number in \[2, 2000\], got 1"):
        root_locus(ps, {"d": (0.005, 0.009, 1)})
    with pytest.raises(LspumpError, match="START equals STOP"):
        root_locus(ps, {"d": (0.005, 0.005, 5)})
    with pytest.raises(LspumpError, match="d = -0.001 is invalid"):
        root_locus(ps, {"d": (-0.001, 0.005, 5)})
    with pytest.raises(LspumpError, match="at least one"):
        root_locus(ps, {})


@pytest.mark.parametrize(
    "vary, kw, message",
    [
        ({"K_AG": (1.0, 2.0, 5)}, {"min_match": 1.01}, r"min_match .* in \(0, 1\]"),
        ({"K_AG": (1.0, 2.0, 5)}, {"min_match": "x"}, "min_match"),
        ({"K_AG": (1.0, 2.0, 5)}, {"min_match": float("nan")}, "min_match"),
        ({"K_AG": (1.0, 2.0, 5)}, {"n": 2.5}, r"^n must be a whole number in \[2, 2000\], got 2.5"),
        ({"K_AG": (1.0, 2.0)}, {"n": None}, r"^n must be a whole number in \[2, 2000\], got None"),
        ({"K_AG": (1.0, 2.0, 5)}, {"progress": 5}, "progress must be a callable"),
        ({"K_AG": (1.0, 2.0, 2.5)}, {}, r"K_AG n must be a whole number in \[2, 2000\], got 2.5"),
        ({"K_AG": (1.0, 2.0, True)}, {}, r"K_AG n must be a whole number in \[2, 2000\], got True"),
        ({"K_AG": "1:2:5"}, {}, "give a range"),
        ({"K_AG": ("a", "b", 3)}, {}, "a range is"),
        ({"K_AG": None}, {}, "give a range"),
        ({"K_AG": [[1.0, 2.0], [3.0, 4.0]]}, {}, "flat list of numbers"),
        ({"K_AG": [1.0, 1.0, 1.0]}, {}, "distinct values"),
        ({"K_AG": [1.0, -2.0, 3.0]}, {}, "K_AG = -2 is invalid"),
        ([("K_AG", 1.0, 2.0, 3), ("K_AG", 3.0, 4.0, 3)], {}, "each key once"),
        ("K_AG=1:2:5", {}, "vary must be"),
    ],
)
def test_bad_arguments_are_named(vary, kw, message):
    """Every malformed argument is an lspump error naming it (the old code hung for ever on
    min_match > 1 and let numpy or Python raise on the others)."""
    with pytest.raises(LspumpError, match=message):
        root_locus(load_set("thesis"), vary, **kw)


def test_a_list_is_the_values_and_a_tuple_the_range():
    ps = load_set("thesis")
    assert list(root_locus(ps, {"K_AG": [100.0, 200.0]}).loci[0].values) == [100.0, 200.0]
    assert list(root_locus(ps, {"K_AG": (1.0, 2.0, 3)}).loci[0].values) == [1.0, 1.5, 2.0]


def test_a_jump_is_not_reported_as_a_hopf_point():
    """Scenario 2 over the FCV area: near 6.46e-5 m^2 the equilibrium's eigenvalues change
    discontinuously (the pump reaches its full-stroke stop); the sign change is a jump."""
    rl = root_locus(load_set("thesis-scenario2"), {"A_o": (3e-5, 9e-5, 13)})
    (c,) = rl.loci[0].crossings
    assert c.kind == "jump" and not c.continuous
    assert 6.4e-5 < c.value < 6.5e-5
    rl = root_locus(load_set("thesis-scenario2"), {"K_SVA": (1e-6, 1e-5, 11)})
    assert rl.loci[0].crossings[0].kind == "hopf"
