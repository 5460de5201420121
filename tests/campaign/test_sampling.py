"""The designs of a campaign: each sampler's points against the library it stands on, the
same point for a design however the chunks are cut, tolerance draws with the asked moments."""

import itertools
import warnings

import numpy as np
import pytest
from scipy.stats import qmc

from lspump.campaign.sampling import design_values, level_mask, level_totals
from lspump.campaign.spec import parse_spec


def spec(sampler, n, extra="", vary=None, chunk=None):
    vary = vary or (
        'K_AG = { low = 1, high = 30, scale = "log" }\n'
        "area_factor_control = { low = 0.3, high = 1.0 }\n"
    )
    ch = f"chunk_size = {chunk}\n" if chunk else ""
    return parse_spec(
        f'[campaign]\nsampler = "{sampler}"\nn = {n}\nseed = 7\n{ch}'
        f'levels = ["eig", "df", "sim"]\n[vary]\n{vary}{extra}'
    )


@pytest.mark.parametrize("sampler", ["sobol", "halton", "lhs"])
def test_qmc_points_are_scipys_and_chunk_independent(sampler):
    s = spec(sampler, 100)
    whole = design_values(s, 0, 100)
    cls = {"sobol": qmc.Sobol, "halton": qmc.Halton, "lhs": qmc.LatinHypercube}[sampler]
    kw = {} if sampler == "lhs" else {"scramble": True}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        U = cls(2, seed=7, **kw).random(100)
    assert np.allclose(whole[:, 0], np.exp(np.log(1) + U[:, 0] * np.log(30)), rtol=1e-14)
    assert np.allclose(whole[:, 1], 0.3 + 0.7 * U[:, 1], rtol=1e-14)
    parts = np.vstack([design_values(s, a, min(a + 17, 100)) for a in range(0, 100, 17)])
    assert np.array_equal(parts, whole)


def test_grid_is_itertools_product_first_key_slowest():
    s = parse_spec(
        '[campaign]\nsampler = "grid"\n[vary]\nK_AG = { values = [1, 2, 3] }\n'
        "margin = { low = 2e6, high = 2.2e6, n = 2 }\n"
    )
    X = design_values(s, 0, s.n_designs)
    assert X.tolist() == [list(p) for p in itertools.product([1, 2, 3], [2e6, 2.2e6])]


def test_saltelli_is_salibs_design():
    from SALib.sample import sobol as saltelli

    s = spec("saltelli", 32)
    assert s.n_designs == 32 * 4
    X = design_values(s, 0, s.n_designs)
    ref = saltelli.sample(
        {
            "num_vars": 2,
            "names": ["K_AG", "area_factor_control"],
            "bounds": [[0.0, np.log(30)], [0.3, 1.0]],
        },
        32,
        calc_second_order=False,
        scramble=True,
        seed=7,
    )
    assert np.allclose(X[:, 0], np.exp(ref[:, 0]), rtol=1e-14)
    assert np.allclose(X[:, 1], ref[:, 1], rtol=1e-14)
    assert np.array_equal(design_values(s, 50, 70), X[50:70])


def test_montecarlo_draws_have_the_asked_moments_and_do_not_depend_on_chunks():
    s = parse_spec(
        '[campaign]\nsampler = "montecarlo"\nn = 4000\nseed = 11\n'
        '[tolerance]\nk_spool = { dist = "normal", rel_sd = 0.02 }\n'
        'd = { dist = "uniform", half_width = "5um" }\n'
        'K_AG = { dist = "normal", sd = 0.1 }\n'
    )
    X = design_values(s, 0, 4000)
    k, d, kag = X.T
    n = 4000
    assert abs(k.mean() - 16800) < 5 * 336 / np.sqrt(n)
    assert k.std() == pytest.approx(336, rel=5 * np.sqrt(2 / n))
    assert d.min() >= 0.007 - 5e-6 and d.max() <= 0.007 + 5e-6
    assert d.std() == pytest.approx(5e-6 / np.sqrt(3), rel=0.05)
    assert kag.mean() == pytest.approx(1.0, abs=5 * 0.1 / np.sqrt(n))
    assert abs(np.corrcoef(k, kag)[0, 1]) < 5 / np.sqrt(n)
    assert np.array_equal(design_values(s, 1234, 1300), X[1234:1300])
    # design i is the generator default_rng([seed, i])
    g = np.random.default_rng([11, 5])
    z, u = g.standard_normal(3), g.random(3)
    assert X[5, 0] == 16800 + 336 * z[0] and X[5, 1] == pytest.approx(0.007 + 5e-6 * (2 * u[1] - 1))


def test_level_subsets_are_seeded_fractions_independent_of_chunks():
    s = spec("lhs", 20000, extra="[sim]\nfraction = 0.1\n[df]\nfraction = 0.5\n")
    m = level_mask(s, "sim", 0, 20000)
    assert m.mean() == pytest.approx(0.1, abs=5 * np.sqrt(0.09 / 20000))
    assert np.array_equal(
        np.concatenate([level_mask(s, "sim", a, a + 1000) for a in range(0, 20000, 1000)]), m
    )
    d = level_mask(s, "df", 0, 20000)
    assert abs(np.corrcoef(m, d)[0, 1]) < 0.03  # separate streams per level
    assert level_mask(s, "eig", 0, 10).all() and not level_mask(s, "orbit", 0, 10).any()
    assert level_totals(s) == {"eig": 20000, "df": int(d.sum()), "sim": int(m.sum())}
