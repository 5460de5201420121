"""Campaign specs: the issue's form parses, every error names the file, line and key before
anything is computed, and the hash covers what determines the results."""

import textwrap

import pytest

from lspump.campaign.spec import CampaignSpec, load_spec, parse_spec
from lspump.errors import LspumpError

ISSUE_FORM = """\
[campaign]
params = "thesis"              # a set name or a .toml file
sampler = "sobol"              # grid | lhs | sobol | halton | montecarlo
n = 600
seed = 1
levels = ["eig", "df"]
[vary]
K_AG = { low = 1, high = 30, scale = "log" }
area_factor_control = { low = 0.3, high = 1.0 }
"""

TOLERANCE_FORM = """\
[campaign]
params = "thesis-scenario2"
sampler = "montecarlo"
n = 50
seed = 3
levels = ["eig"]
[overrides]
K_AG = 14
[tolerance]                    # montecarlo: around the base values
k_spool = { dist = "normal", rel_sd = 0.02 }
d = { dist = "uniform", half_width = "5um" }
"""


def test_the_issue_form_parses():
    s = parse_spec(ISSUE_FORM, source="spec.toml")
    assert s.sampler == "sobol" and s.n_designs == 600 and s.seed == 1
    assert s.levels == ("eig", "df") and s.keys == ("K_AG", "area_factor_control")
    k, a = s.vary
    assert (k.low, k.high, k.scale) == (1.0, 30.0, "log")
    assert (a.low, a.high, a.scale) == (0.3, 1.0, "linear")
    assert s.base.area_factor_control == 1.0 and s.cases == ("actuator", "spool")
    assert s.n_chunks * s.chunk_size >= 600 > (s.n_chunks - 1) * s.chunk_size


def test_tolerance_form_resolves_nominal_and_units():
    s = parse_spec(TOLERANCE_FORM, source="t.toml")
    assert s.base.K_AG == 14.0 and s.base.area_factor_control == 0.34
    k, d = s.tolerance
    assert k.dist == "normal" and k.relative and k.absolute_width == pytest.approx(0.02 * 16800)
    assert d.dist == "uniform" and not d.relative and d.absolute_width == pytest.approx(5e-6)
    assert s.keys == ("k_spool", "d") and s.n_designs == 50


def test_grid_points_per_key_and_total():
    s = parse_spec("""[campaign]
sampler = "grid"
n = 12
[vary]
K_AG = { low = 1, high = 30, n = 4, scale = "log" }
margin = { low = "18bar", high = "26bar", n = 3 }
""")
    assert s.n_designs == 12
    assert s.vary[1].axis().tolist() == pytest.approx([1.8e6, 2.2e6, 2.6e6])
    s2 = parse_spec("""[campaign]
sampler = "grid"
n = 16
[vary]
K_AG = { low = 1, high = 30 }
V_c = { values = ["0.25L", "0.5L", "1L", "2L"] }
""")
    assert s2.vary[0].n == 4 and s2.vary[1].values == pytest.approx((2.5e-4, 5e-4, 1e-3, 2e-3))


def test_hash_covers_results_not_the_label():
    a = parse_spec(ISSUE_FORM)
    assert parse_spec(ISSUE_FORM).spec_hash == a.spec_hash
    assert (
        parse_spec(ISSUE_FORM.replace("[campaign]", '[campaign]\nname = "x"')).spec_hash
        == a.spec_hash
    )
    for old, new in (
        ("n = 600", "n = 601"),
        ("seed = 1", "seed = 2"),
        ('"eig", "df"', '"eig"'),
        ("high = 30", "high = 31"),
        ('params = "thesis"', 'params = "appendix-c"'),
    ):
        assert parse_spec(ISSUE_FORM.replace(old, new)).spec_hash != a.spec_hash, old
    back = CampaignSpec.from_dict(a.to_dict())
    assert back.spec_hash == a.spec_hash and back.n_designs == a.n_designs


def test_params_file_relative_to_the_spec(tmp_path):
    (tmp_path / "pump.toml").write_text('[meta]\nbase = "thesis"\n[parameters]\nK_AG = 7\n')
    (tmp_path / "spec.toml").write_text(ISSUE_FORM.replace('"thesis"', '"pump.toml"'))
    s = load_spec(tmp_path / "spec.toml")
    assert s.base.K_AG == 7.0


def _line(text, needle):
    return next(i for i, ln in enumerate(text.splitlines(), 1) if needle in ln)


# (TOML text, text on the error's line, what the message names)
BAD = [
    (
        ISSUE_FORM.replace('sampler = "sobol"', 'sampler = "sobl"'),
        "sampler =",
        "[campaign] sampler: unknown sampler 'sobl'; did you mean 'sobol'",
    ),
    (
        ISSUE_FORM.replace("seed = 1", "seed = 1\nworkers = 4"),
        "workers =",
        "[campaign] workers: unknown key",
    ),
    (
        ISSUE_FORM.replace("K_AG =", "K_AGG ="),
        "K_AGG =",
        "[vary] K_AGG: unknown parameter 'K_AGG'; did you mean K_AG",
    ),
    (
        ISSUE_FORM.replace('scale = "log"', 'scale = "logx"'),
        "K_AG =",
        "[vary] K_AG.scale: scale must be 'linear' or 'log', got 'logx'",
    ),
    (
        ISSUE_FORM.replace("low = 0.3, high = 1.0", "low = 0.5, high = 0.5"),
        "area_factor_control",
        "[vary] area_factor_control: empty range: low = high = 0.5",
    ),
    (
        ISSUE_FORM.replace("low = 0.3, high = 1.0", "low = 1.0, high = 0.3"),
        "area_factor_control",
        "[vary] area_factor_control: low = 1 is above high = 0.3",
    ),
    (
        ISSUE_FORM.replace("low = 1, high = 30", "low = -1, high = 30"),
        "K_AG =",
        "[vary] K_AG.low: a log scale needs low > 0",
    ),
    (
        ISSUE_FORM.replace("low = 1, high = 30", "low = 1, high = 3e9"),
        "K_AG =",
        "[vary] K_AG.high: parameter K_AG",
    ),
    (
        ISSUE_FORM.replace("low = 1, high = 30", "low = 1, hihg = 30"),
        "K_AG =",
        "[vary] K_AG.hihg: unknown field 'hihg'; did you mean 'high'",
    ),
    (
        ISSUE_FORM.replace("low = 1, high = 30", 'low = "1bar", high = 30'),
        "K_AG =",
        "[vary] K_AG.low:",
    ),
    (
        ISSUE_FORM.replace('["eig", "df"]', '["eig", "dff"]'),
        "levels =",
        "[campaign] levels: unknown level 'dff'; did you mean 'df'",
    ),
    (
        ISSUE_FORM.replace("n = 600", "n = 0"),
        "n = 0",
        "[campaign] n: must be a whole number in [1, ",
    ),
    (ISSUE_FORM.replace("n = 600", 'n = "600"'), "n = ", "[campaign] n: must be a whole number"),
    (
        ISSUE_FORM.replace('params = "thesis"', 'params = "thesiss"'),
        "params =",
        "[campaign] params: unknown parameter set 'thesiss'",
    ),
    (ISSUE_FORM + "[sim]\nt_end = 6\n", "[sim]", "[sim]: [sim] is given but 'sim' is not in"),
    (
        ISSUE_FORM.replace('["eig", "df"]', '["eig", "sim"]') + "[sim]\nt_end = 0.0001\n",
        "t_end",
        "[sim] t_end: ",
    ),
    (
        ISSUE_FORM.replace('["eig", "df"]', '["eig", "df"]') + "[df]\nfraction = 1.5\n",
        "fraction",
        "[df] fraction: must be a number in (0, 1]",
    ),
    (
        ISSUE_FORM + '[df]\ncases = ["actuatr"]\n',
        "cases",
        "[df] cases: unknown case 'actuatr'; did you mean 'actuator'",
    ),
    (
        ISSUE_FORM + "[varry]\nK_AG = 1\n",
        "[varry]",
        "unknown table or key [varry]; did you mean 'vary'",
    ),
    (
        ISSUE_FORM + '[tolerance]\nk_spool = { dist = "normal", rel_sd = 0.02 }\n',
        "[tolerance]",
        "[tolerance]: [tolerance] is for sampler 'montecarlo', not 'sobol'",
    ),
    (ISSUE_FORM + '[overrides]\nmargin = "2 L"\n', "margin =", "[overrides] margin:"),
    (ISSUE_FORM + "[overrides]\nmargin = -3\n", "margin =", "[overrides] margin: parameter"),
    (
        TOLERANCE_FORM.replace('dist = "normal"', 'dist = "gauss"'),
        "k_spool =",
        "[tolerance] k_spool.dist: unknown distribution 'gauss'; use 'normal' or 'uniform'",
    ),
    (
        TOLERANCE_FORM.replace("rel_sd = 0.02", "half_width = 0.02"),
        "k_spool =",
        "[tolerance] k_spool.half_width: half_width does not belong to a normal distribution",
    ),
    (
        TOLERANCE_FORM.replace("rel_sd = 0.02", "rel_sd = -0.02"),
        "k_spool =",
        "[tolerance] k_spool.rel_sd: must be > 0",
    ),
    (
        TOLERANCE_FORM.replace("rel_sd = 0.02", "rel_sd = 0.02, sd = 3"),
        "k_spool =",
        "[tolerance] k_spool: give exactly one of sd, rel_sd",
    ),
    (
        TOLERANCE_FORM.replace("k_spool =", "P_tank =").replace("[overrides]", "[overrides]"),
        "P_tank =",
        "[tolerance] P_tank.rel_sd: the nominal P_tank is 0",
    ),
    (TOLERANCE_FORM.replace("k_spool =", "N ="), "N =", "[tolerance] N: N is a whole number"),
    (
        TOLERANCE_FORM.replace('sampler = "montecarlo"', 'sampler = "lhs"'),
        "[tolerance]",
        "[tolerance]: [tolerance] is for sampler 'montecarlo', not 'lhs'",
    ),
    (
        ISSUE_FORM.replace('sampler = "sobol"', 'sampler = "montecarlo"'),
        "[vary]",
        "[vary]: the montecarlo sampler draws around the base design",
    ),
    (
        ISSUE_FORM.replace('sampler = "sobol"', 'sampler = "saltelli"'),
        "n = 600",
        "[campaign] n: a Saltelli design needs n (its base sample) a power of 2",
    ),
    (
        ISSUE_FORM.replace('sampler = "sobol"', 'sampler = "grid"'),
        "n = 600",
        "[campaign] n: n = 600 is not a whole number of points per key",
    ),
    (
        ISSUE_FORM.replace('scale = "log" }', 'scale = "log", n = 5 }'),
        "K_AG =",
        "[vary] K_AG.n: points per key are for the grid sampler",
    ),
    (
        ISSUE_FORM.replace("K_AG = {", "N = { values = [9, 10], "),
        "N = {",
        "[vary] N.values: explicit values are for the grid sampler",
    ),
    (ISSUE_FORM.replace("n = 600", "n = 600\nn = 601"), "n = 601", "not valid TOML"),
]


@pytest.mark.parametrize("text, line_has, needle", BAD, ids=[b[2][:40] for b in BAD])
def test_bad_spec_fails_at_once_with_line_and_key(text, line_has, needle):
    with pytest.raises(LspumpError) as e:
        parse_spec(text, source="spec.toml")
    msg = str(e.value)
    assert msg.startswith(f"spec.toml:{_line(text, line_has)}: "), msg
    assert needle in msg, msg


def test_missing_tables_and_keys():
    with pytest.raises(LspumpError, match="no \\[campaign\\] table"):
        parse_spec("[vary]\nK_AG = { low = 1, high = 2 }\n", source="s.toml")
    with pytest.raises(LspumpError, match=r"s.toml:1: \[campaign\]: missing; one of grid"):
        parse_spec("[campaign]\nn = 3\n", source="s.toml")
    with pytest.raises(LspumpError, match="needs a \\[vary\\] table"):
        parse_spec('[campaign]\nsampler = "lhs"\nn = 3\n', source="s.toml")
    with pytest.raises(LspumpError, match="needs a \\[tolerance\\] table"):
        parse_spec('[campaign]\nsampler = "montecarlo"\nn = 3\n', source="s.toml")


def test_spec_file_errors(tmp_path):
    with pytest.raises(LspumpError, match="not found"):
        load_spec(tmp_path / "none.toml")
    with pytest.raises(LspumpError, match="is a folder"):
        load_spec(tmp_path)
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe[campaign]")
    with pytest.raises(LspumpError, match="not UTF-8"):
        load_spec(f)


def test_sub_table_form_locates_fields():
    text = textwrap.dedent("""\
        [campaign]
        sampler = "lhs"
        n = 10
        [vary.K_AG]
        low = 1
        high = 30
        scale = "lg"
        """)
    with pytest.raises(LspumpError) as e:
        parse_spec(text, source="s.toml")
    assert str(e.value).startswith("s.toml:7: [vary] K_AG.scale:"), str(e.value)


ORBIT_FORM = ISSUE_FORM.replace('["eig", "df"]', '["eig", "sim", "orbit"]')


def test_orbit_and_sim_tables_take_the_option_objects():
    """[orbit] takes every ShootingOptions field, [orbit.settle] the SettleOptions,
    [orbit.solver] and [sim.solver] a Solver; the defaults keep the hash of a spec written
    before these tables existed, and the options survive the store's round trip."""
    from lspump import Solver
    from lspump.orbits.options import SettleOptions, ShootingOptions

    plain = parse_spec(ORBIT_FORM, source="spec.toml")
    assert plain.orbit == ShootingOptions() and plain.sim.solver == Solver()
    assert "orbit" not in plain.identity()  # unchanged hash for the defaults
    text = ORBIT_FORM + textwrap.dedent(
        """\
        [sim]
        t_end = 2.0
        [sim.solver]
        rtol = 1e-7
        integrator = "casadi"
        [orbit]
        fraction = 0.5
        segments = 4
        tol = 1e-6
        max_iter = 40
        max_period_ratio = 3.0
        [orbit.settle]
        t_max = 12.0
        settle_tol = 0.02
        [orbit.solver]
        rtol = 1e-10
        atol = 1e-10
        """
    )
    s = parse_spec(text, source="spec.toml")
    assert s.orbit == ShootingOptions(
        segments=4,
        tol=1e-6,
        max_iter=40,
        max_period_ratio=3.0,
        settle=SettleOptions(t_max=12.0, settle_tol=0.02),
    )
    assert s.orbit_solver == Solver(rtol=1e-10, atol=1e-10)
    assert s.sim.solver == Solver(integrator="casadi", rtol=1e-7, atol=1e-6)
    assert s.fraction("orbit") == 0.5 and s.sim.t_end == 2.0
    assert s.spec_hash != plain.spec_hash
    back = CampaignSpec.from_dict(s.to_dict())
    assert back.spec_hash == s.spec_hash and back.orbit == s.orbit
    assert back.sim == s.sim and back.orbit_solver == s.orbit_solver
    # [sim] rtol/atol of the older form still read, into the solver
    old = parse_spec(ORBIT_FORM + "[sim]\nrtol = 1e-8\natol = 1e-7\n", source="spec.toml")
    assert old.sim.solver == Solver(rtol=1e-8, atol=1e-7) and old.sim.rtol == 1e-8


@pytest.mark.parametrize(
    "extra, line_has, needle",
    [
        ("[orbit]\ntol = -1\n", "tol = -1", "[orbit] tol: tol must be a number in (0, 0.1]"),
        ("[orbit]\nmax_iter = 0\n", "max_iter", "[orbit] max_iter: max_iter must be a whole"),
        ("[orbit]\nsegments = 2.0\n", "segments", "[orbit] segments: segments must be a whole"),
        ("[orbit]\nsegmets = 2\n", "segmets", "[orbit] segmets: unknown key; did you mean"),
        (
            "[orbit.settle]\nt_max = 0\n",
            "t_max",
            "[orbit] settle.t_max: t_max must be a number in (0, 3600] s",
        ),
        ("[orbit.settle]\ntmax = 3\n", "tmax", "[orbit] settle.tmax: unknown key; did you mean"),
        ("[orbit.solver]\nrtol = 1.0\n", "rtol = 1.0", "[orbit] solver.rtol: "),
        ("[orbit]\nsolver = 3\n", "solver = 3", "[orbit] solver: must be a table"),
        ("[sim.solver]\natol = -1\n", "atol = -1", "[sim] solver.atol: "),
        ("[sim.solver]\nrtl = 1e-6\n", "rtl", "[sim] solver.rtl: unknown key; did you mean"),
        ("[sim]\nrtol = 0.5\n", "rtol = 0.5", "[sim] rtol: "),
        (
            "[sim]\nrtol = 1e-7\n[sim.solver]\nrtol = 1e-8\n",
            "rtol = 1e-7",
            "[sim] rtol: rtol is given here and in [sim.solver]",
        ),
        ("[sim]\nt_end = true\n", "t_end", "[sim] t_end: must be a number in (0, 60] s"),
    ],
)
def test_orbit_and_sim_tables_reject_bad_values_at_their_line(extra, line_has, needle):
    text = ORBIT_FORM + extra
    with pytest.raises(LspumpError) as e:
        parse_spec(text, source="spec.toml")
    msg = str(e.value)
    assert msg.startswith(f"spec.toml:{_line(text, line_has)}: "), msg
    assert needle in msg, msg


def test_orbit_settings_are_named_among_the_differences():
    plain = parse_spec(ORBIT_FORM)
    tuned = parse_spec(ORBIT_FORM + "[orbit]\nsegments = 4\n")
    assert plain.differences(tuned.identity()) == ["orbit"]
    assert tuned.differences(plain.identity()) == ["orbit"]
    assert plain.differences(plain.identity()) == []
