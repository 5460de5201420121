"""Bad and damaged files of the features added since the first bad-input suite: campaign spec
files, work-cycle files, result files read back (``lspump.results.load_result``) and damaged
campaign stores. Each case one bad file: through the CLI exit status 2 with one line naming
the file (and line and key where there is one) and the problem, nothing written; through the
API lspump's own error."""

import json
import re
import shutil

import pandas as pd
import pytest

from lspump.errors import LspumpError
from lspump.results import load_result

# ------------------------------------------------------------------ campaign spec files
B = '[campaign]\nparams = "thesis"\nsampler = "lhs"\nn = 8\nlevels = ["eig"]\n'
V = "[vary]\nK_AG = { low = 1, high = 30 }\n"
M = '[campaign]\nparams = "thesis"\nsampler = "montecarlo"\nn = 8\nlevels = ["eig"]\n'

SPECS = [
    ("n-zero", B.replace("n = 8", "n = 0") + V, r"\[campaign\] n: must be .*, got 0"),
    ("n-neg", B.replace("n = 8", "n = -5") + V, r"\[campaign\] n: must be .*, got -5"),
    ("n-float", B.replace("n = 8", "n = 8.5") + V, r"\[campaign\] n: must be .*, got 8\.5"),
    ("n-str", B.replace("n = 8", 'n = "8"') + V, r"\[campaign\] n: must be .*, got '8'"),
    (
        "n-huge",
        B.replace("n = 8", "n = 100000000000") + V,
        r"\[campaign\] n: must be .*, got 100000000000",
    ),
    ("n-bool", B.replace("n = 8", "n = true") + V, r"\[campaign\] n: must be .*, got True"),
    ("seed-neg", B + "seed = -1\n" + V, r"\[campaign\] seed: must be .*, got -1"),
    ("seed-float", B + "seed = 1.5\n" + V, r"\[campaign\] seed: must be .*, got 1\.5"),
    (
        "levels-bogus",
        B.replace('["eig"]', '["eig", "fem"]') + V,
        r"\[campaign\] levels: unknown level 'fem'; levels: eig, df, orbit, sim",
    ),
    (
        "levels-dup",
        B.replace('["eig"]', '["eig", "eig"]') + V,
        r"\[campaign\] levels: a level is listed twice",
    ),
    (
        "levels-str",
        B.replace('["eig"]', '"eig"') + V,
        r"\[campaign\] levels: must be .*, got 'eig'",
    ),
    ("chunk-0", B + "chunk_size = 0\n" + V, r"\[campaign\] chunk_size: must be .*, got 0"),
    ("chunk-neg", B + "chunk_size = -4\n" + V, r"\[campaign\] chunk_size: must be .*, got -4"),
    (
        "params-missing-set",
        B.replace('"thesis"', '"nosuch"') + V,
        r"\[campaign\] params: unknown parameter set 'nosuch' \(not a built-in set nor a",
    ),
    (
        "params-file-missing",
        B.replace('"thesis"', '"none.toml"') + V,
        r"\[campaign\] params: parameter file .*none\.toml: not found",
    ),
    (
        "unknown-campaign-key",
        B + "nn = 3\n" + V,
        r"\[campaign\] nn: unknown key; did you mean 'n'\?; keys: name, params, system, sampler, n,",
    ),
    (
        "no-vary",
        B,
        r"sampler 'lhs' needs a \[vary\] table \(key = \{ low = \.\.\., high = \.\.\. \}\)",
    ),
    (
        "vary-low-gt-high",
        B + "[vary]\nK_AG = { low = 30, high = 1 }\n",
        r"\[vary\] K_AG: low = 30 is above high = 1",
    ),
    (
        "vary-low-eq-high",
        B + "[vary]\nK_AG = { low = 3, high = 3 }\n",
        r"\[vary\] K_AG: empty range: low = high = 3",
    ),
    (
        "vary-log-neg",
        B + '[vary]\nK_AG = { low = -1, high = 3, scale = "log" }\n',
        r"\[vary\] K_AG\.low: a log scale needs low > 0, got -1",
    ),
    (
        "vary-scale-bogus",
        B + '[vary]\nK_AG = { low = 1, high = 3, scale = "exp" }\n',
        r"\[vary\] K_AG\.scale: scale must be .*, got 'exp'",
    ),
    (
        "vary-unknown-key",
        B + "[vary]\nbogus = { low = 1, high = 3 }\n",
        r"\[vary\] bogus: unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        "vary-choice-key",
        B + "[vary]\nload_model = { low = 1, high = 3 }\n",
        r"\[vary\] load_model: is not a numeric parameter",
    ),
    (
        "vary-not-table",
        B + "[vary]\nK_AG = 3\n",
        r"\[vary\] K_AG: expected a table \{ low = \.\.\., high = \.\.\. \}, got 3",
    ),
    (
        "vary-missing-high",
        B + "[vary]\nK_AG = { low = 1 }\n",
        r"\[vary\] K_AG: missing 'high' \(a range is \{ low = \.\.\., high = \.\.\. \}\)",
    ),
    (
        "vary-unit-wrong",
        B + '[vary]\nd = { low = "5 bar", high = "9 bar" }\n',
        r"\[vary\] d\.low: \[vary\] d low: unit 'bar' is a Pa unit, but \[vary\] d low is in m",
    ),
    (
        "vary-outside-phys",
        B + "[vary]\nbeta = { low = 1e9, high = 1e300 }\n",
        r"\[vary\] beta\.high: parameter beta \(fluid bulk modulus\) = 1e\+300 Pa is outside",
    ),
    (
        "vary-nan",
        B + "[vary]\nK_AG = { low = nan, high = 3 }\n",
        r"\[vary\] K_AG\.low: must be .*, got nan",
    ),
    (
        "vary-inf",
        B + "[vary]\nK_AG = { low = 1, high = inf }\n",
        r"\[vary\] K_AG\.high: must be .*, got inf",
    ),
    (
        "vary-unknown-field",
        B + "[vary]\nK_AG = { low = 1, high = 3, step = 1 }\n",
        r"\[vary\] K_AG\.step: unknown field 'step'; fields: low, high, scale, n, values",
    ),
    (
        "vary-same-as-override",
        B + "[overrides]\nK_AG = 3\n" + V,
        r"\[vary\] K_AG: K_AG is also set in \[overrides\]; a varied key takes its values",
    ),
    (
        "override-bogus",
        B + "[overrides]\nbogus = 3\n" + V,
        r"\[overrides\] bogus: unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        "override-bad-value",
        B + "[overrides]\nK_AG = -3\n" + V,
        r"\[overrides\] K_AG: parameter K_AG \(actuator viscous damping gain\) must be .*, got -3\.0",
    ),
    (
        "override-str",
        B + '[overrides]\nK_AG = "abc"\n' + V,
        r"\[overrides\] K_AG: parameter K_AG: cannot parse 'abc' as a number with an",
    ),
    (
        "tol-rel-sd-1e6",
        M + '[tolerance]\nK_AG = { dist = "normal", rel_sd = 1e6 }\n',
        r"\[tolerance\] K_AG\.rel_sd: rel_sd = 1e\+06: 50 % of the samples would fall outside",
    ),
    (
        "tol-sd-huge",
        M + '[tolerance]\nbeta = { dist = "normal", sd = 1e12 }\n',
        r"\[tolerance\] beta\.sd: sd = 1e\+12: 96 % of the samples would fall outside the",
    ),
    (
        "tol-neg",
        M + '[tolerance]\nK_AG = { dist = "normal", rel_sd = -0.1 }\n',
        r"\[tolerance\] K_AG\.rel_sd: must be .*, got -0\.1",
    ),
    (
        "tol-dist-bogus",
        M + '[tolerance]\nK_AG = { dist = "cauchy", rel_sd = 0.1 }\n',
        r"\[tolerance\] K_AG\.dist: unknown distribution 'cauchy'; use 'normal' or 'uniform'",
    ),
    (
        "tol-two-widths",
        M + '[tolerance]\nK_AG = { dist = "normal", rel_sd = 0.1, sd = 0.1 }\n',
        r"\[tolerance\] K_AG: give exactly one of sd, rel_sd",
    ),
    (
        "tol-wrong-width",
        M + '[tolerance]\nK_AG = { dist = "normal", half_width = 0.1 }\n',
        r"\[tolerance\] K_AG\.half_width: half_width does not belong to a normal",
    ),
    (
        "tol-no-dist",
        M + "[tolerance]\nK_AG = { rel_sd = 0.1 }\n",
        r"\[tolerance\] K_AG: missing dist \('normal' or 'uniform'\)",
    ),
    ("tol-none", M, r"sampler 'montecarlo' needs a \[tolerance\] table"),
    (
        "tol-with-lhs",
        B + V + '[tolerance]\nK_AG = { dist = "normal", rel_sd = 0.1 }\n',
        r"\[tolerance\]: \[tolerance\] is for sampler 'montecarlo', not 'lhs'",
    ),
    (
        "tol-unit-wrong",
        M + '[tolerance]\nd = { dist = "uniform", half_width = "5 bar" }\n',
        r"\[tolerance\] d\.half_width: \[tolerance\] d half_width: unit 'bar' is a Pa unit,",
    ),
    (
        "sim-tend-0",
        B.replace('["eig"]', '["eig", "sim"]') + V + "[sim]\nt_end = 0\n",
        r"\[sim\] t_end: must be .*, got 0",
    ),
    (
        "sim-tend-huge",
        B.replace('["eig"]', '["eig", "sim"]') + V + "[sim]\nt_end = 1e9\n",
        r"\[sim\] t_end: must be .*, got 1000000000\.0",
    ),
    (
        "sim-fraction-2",
        B.replace('["eig"]', '["eig", "sim"]') + V + "[sim]\nfraction = 2\n",
        r"\[sim\] fraction: must be .*, got 2",
    ),
    (
        "sim-fraction-0",
        B.replace('["eig"]', '["eig", "sim"]') + V + "[sim]\nfraction = 0\n",
        r"\[sim\] fraction: must be .*, got 0",
    ),
    (
        "sim-rtol-0",
        B.replace('["eig"]', '["eig", "sim"]') + V + "[sim]\nrtol = 0\n",
        r"\[sim\] rtol: solver rtol must be .*, got 0",
    ),
    (
        "sim-unknown",
        B.replace('["eig"]', '["eig", "sim"]') + V + "[sim]\nt_endd = 3\n",
        r"\[sim\] t_endd: unknown key; did you mean 't_end'\?; keys: fraction, t_end, rtol,",
    ),
    (
        "sim-without-level",
        B + V + "[sim]\nt_end = 3\n",
        r"\[sim\]: \[sim\] is given but 'sim' is not in \[campaign\] levels",
    ),
    (
        "orbit-fraction-neg",
        B.replace('["eig"]', '["eig", "orbit"]') + V + "[orbit]\nfraction = -0.1\n",
        r"\[orbit\] fraction: must be .*, got -0\.1",
    ),
    (
        "orbit-unknown",
        B.replace('["eig"]', '["eig", "orbit"]') + V + "[orbit]\nsegmentz = 3\n",
        r"\[orbit\] segmentz: unknown key; did you mean 'segments' or 'max_segments'\?;",
    ),
    (
        "orbit-seg-0",
        B.replace('["eig"]', '["eig", "orbit"]') + V + "[orbit]\nsegments = 0\n",
        r"\[orbit\] segments: segments must be .*, got 0",
    ),
    (
        "df-unknown",
        B.replace('["eig"]', '["eig", "df"]') + V + "[df]\nbogus = 1\n",
        r"\[df\] bogus: unknown key; keys: fraction, cases",
    ),
    (
        "unknown-table",
        B + V + "[extra]\na = 1\n",
        r"unknown table or key \[extra\]; tables: \[campaign\], \[overrides\], \[vary\],",
    ),
    ("bad-toml", B + V + "K_AG = = 3\n", r"not valid TOML: Invalid value \(at line 8, column 8\)"),
    (
        "dup-key",
        B + "[vary]\nK_AG = { low = 1, high = 3 }\nK_AG = { low = 1, high = 3 }\n",
        r"not valid TOML: Cannot overwrite a value \(at line 8, column 29\)",
    ),
    (
        "grid-n-not-product",
        B.replace('"lhs"', '"grid"') + "[vary]\nK_AG = { low = 1, high = 3, n = 3 }\n",
        r"\[campaign\] n: n = 8 but the grid in \[vary\] has 3 points",
    ),
    (
        "saltelli-n-odd",
        B.replace('"lhs"', '"saltelli"').replace("n = 8", "n = 7") + V,
        r"\[campaign\] n: a Saltelli design needs n \(its base sample\) a power of 2, got 7",
    ),
    (
        "binary-garbage",
        "\x00\x01\x02",
        r"not valid TOML: Invalid statement \(at line 1, column 1\)",
    ),
    (
        "vary-same-as-override",
        B + "[overrides]\nK_AG = 3\n" + V,
        r"\[vary\] K_AG: K_AG is also set in \[overrides\]",
    ),
]


def _line(result):
    lines = [ln for ln in result.stderr.strip().splitlines() if not ln.startswith("warning:")]
    return lines[-1] if lines else ""


@pytest.mark.parametrize("case,text,pattern", SPECS, ids=[c[0] for c in SPECS])
def test_bad_campaign_spec(tmp_path, cli, cli_error, case, text, pattern):
    (tmp_path / "c.toml").write_text(text)
    r = cli("campaign", "run", "c.toml", "--store", "st", "--engine", "serial")
    cli_error(r, "c.toml", tmp_path, ["c.toml"])  # no store created
    assert re.search(pattern, _line(r)), (pattern, _line(r))


@pytest.mark.parametrize(
    "tol,share",
    [("rel_sd = 0.5", "2.28"), ("sd = 1.5", "25.2"), ("rel_half_width = 0.9", None)],
)
def test_wide_tolerance_warned_with_its_physical_reason(tol, share):
    """Between 1 % and a third of the samples outside the physical range: warned (the invalid
    designs are rows with a note); from a third on refused (rel_sd = 1e6 ran silently)."""
    import warnings

    from lspump.campaign import parse_spec
    from lspump.errors import ParameterRangeWarning

    text = (
        M
        + f'[tolerance]\nK_AG = {{ dist = "{"uniform" if "half" in tol else "normal"}", {tol} }}\n'
    )
    if share is None:  # 0.1 .. 1.9 N s/m: inside the physical range
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            parse_spec(text)
        return
    with pytest.warns(
        ParameterRangeWarning, match=rf"{re.escape(share)} % of the samples would fall"
    ):
        parse_spec(text)


# ------------------------------------------------------------------ work-cycle files
H = (
    '[cycle]\nname = "c"\nparams = "thesis"\nstart = "trim"\ndt = "0.1 ms"\n'
    'source = "x"\ndescription = "y"\n'
)
P = '[[phase]]\nname = "a"\nend = "2 s"\n'
I = '[inputs.A_o]\nunit = "mm^2"\nsource = "s"\npoints = [[0, 37.5], [2, 37.5]]\n'

CYCLES = [
    (
        "no-source",
        H.replace('source = "x"\n', "") + P + I,
        r"\[cycle\]: source: missing or empty: say where the cycle's numbers come from",
    ),
    (
        "dt-0",
        H.replace('"0.1 ms"', '"0 ms"') + P + I,
        r"\[cycle\] dt: 0 s is outside 1e-06 \.\. 0\.01 s",
    ),
    (
        "dt-neg",
        H.replace('"0.1 ms"', '"-1 ms"') + P + I,
        r"\[cycle\] dt: -0\.001 s is outside 1e-06 \.\. 0\.01 s",
    ),
    (
        "dt-unit-wrong",
        H.replace('"0.1 ms"', '"0.1 bar"') + P + I,
        r"\[cycle\] dt: time: unit 'bar' is a Pa unit, but time is in s",
    ),
    (
        "dt-huge",
        H.replace('"0.1 ms"', '"10 s"') + P + I,
        r"\[cycle\] dt: 10 s is outside 1e-06 \.\. 0\.01 s",
    ),
    (
        "start-bogus",
        H.replace('"trim"', '"hot"') + P + I,
        r"\[cycle\] start: must be .*, got 'hot'",
    ),
    (
        "phase-end-decreasing",
        H + '[[phase]]\nname = "a"\nend = "2 s"\n[[phase]]\nname = "b"\nend = "1 s"\n' + I,
        r"\[\[phase\]\] #2 end: 1 s: a phase must end after the previous one \(2 s\)",
    ),
    (
        "phase-no-name",
        H + '[[phase]]\nend = "2 s"\n' + I,
        r"\[\[phase\]\] #1: every phase has a name \(a text\)",
    ),
    (
        "phase-dup-name",
        H + '[[phase]]\nname = "a"\nend = "1 s"\n[[phase]]\nname = "a"\nend = "2 s"\n' + I,
        r"\[\[phase\]\] #2 name: phase name 'a' is used twice",
    ),
    (
        "phase-end-unit",
        H + '[[phase]]\nname = "a"\nend = "2 bar"\n' + I,
        r"\[\[phase\]\] #1 end: time: unit 'bar' is a Pa unit, but time is in s",
    ),
    (
        "input-unknown",
        H + P + I.replace("A_o", "A_x"),
        r"\[inputs\.A_x\]: unknown input; did you mean 'A_o'\?; inputs: A_o, flow, omega_p,",
    ),
    (
        "input-unit-wrong",
        H + P + I.replace('"mm^2"', '"bar"'),
        r"\[inputs\.A_o\] unit: 'bar' is a Pa unit; A_o is in m\^2 \(e\.g\. 'mm\^2'\)",
    ),
    (
        "input-points-empty",
        H + P + I.replace("[[0, 37.5], [2, 37.5]]", "[]"),
        r"\[inputs\.A_o\] points: must be a non-empty list of \[time, value\] pairs, e\.g\. \[\[0,",
    ),
    (
        "input-points-decreasing-t",
        H + P + I.replace("[[0, 37.5], [2, 37.5]]", "[[0, 37.5], [2, 37.5], [1, 30]]"),
        r"\[inputs\.A_o\] points: point 3: time 1 s does not increase \(previous 2 s\);",
    ),
    (
        "input-points-neg-area",
        H + P + I.replace("[[0, 37.5], [2, 37.5]]", "[[0, -37.5], [2, 37.5]]"),
        r"\[inputs\.A_o\] points: point 1 \(t = 0 s\): value -37\.5 mm\^2 is outside 0 \.\. 100000",
    ),
    (
        "input-points-nan",
        H + P + I.replace("[[0, 37.5], [2, 37.5]]", "[[0, nan], [2, 37.5]]"),
        r"\[inputs\.A_o\] points: point 1 \(t = 0 s\): value nan mm\^2 is outside 0 \.\. 100000",
    ),
    (
        "input-points-triple",
        H + P + I.replace("[[0, 37.5], [2, 37.5]]", "[[0, 37.5, 1], [2, 37.5]]"),
        r"\[inputs\.A_o\] points: must be a non-empty list of \[time, value\] pairs, e\.g\. \[\[0,",
    ),
    (
        "input-points-str",
        H + P + I.replace("[[0, 37.5], [2, 37.5]]", '"0:37.5"'),
        r"\[inputs\.A_o\] points: must be a non-empty list of \[time, value\] pairs, e\.g\. \[\[0,",
    ),
    (
        "input-speed-huge",
        H + P + '[inputs.omega_p]\nunit = "rpm"\nsource = "s"\npoints = [[0, 1e9], [2, 1e9]]\n',
        r"\[inputs\.omega_p\] points: point 1 \(t = 0 s\): value 1e\+09 rpm is outside 0 \.\.",
    ),
    (
        "no-inputs",
        H + P,
        r"\[cycle\]: no schedule: a cycle sets at least one of A_o, flow, omega_p, p_load",
    ),
    (
        "unknown-cycle-key",
        H + 'colour = "red"\n' + P + I,
        r"\[cycle\] colour: unknown key; did you mean 'source'\?; keys: name, title,",
    ),
    (
        "p_load-in-motor-mode",
        H + P + '[inputs.p_load]\nunit = "bar"\nsource = "s"\npoints = [[0, 100], [2, 100]]\n',
        r"\[inputs\.p_load\]: the load pressure is an input only",
    ),
]


@pytest.mark.parametrize("case,text,pattern", CYCLES, ids=[c[0] for c in CYCLES])
def test_bad_work_cycle(tmp_path, cli, cli_error, case, text, pattern):
    (tmp_path / "c.toml").write_text(text)
    r = cli("efficiency", "--cycle", "c.toml", "--out", "p.csv", "-q")
    cli_error(r, "c.toml", tmp_path, ["c.toml"])
    assert re.search(pattern, _line(r)), (pattern, _line(r))


# ------------------------------------------------------------------ result files read back
def _parquet_bytes(tmp_path):
    f = tmp_path / "_plain.parquet"
    pd.DataFrame({"a": [1, 2]}).to_parquet(f)
    b = f.read_bytes()
    f.unlink()
    return b


RESULT_FILES = [
    ("empty.json", lambda good: b"", r"empty\.json: not valid JSON"),
    ("garbage.json", lambda good: b"{not json", r"garbage\.json: not valid JSON"),
    (
        "list.json",
        lambda good: b"[1,2]",
        r"list\.json: not an lspump result \(no 'result_type' key",
    ),
    ("no-type.json", lambda good: b'{"a": 1}', r"no-type\.json: not an lspump result"),
    (
        "unknown-type.json",
        lambda good: b'{"result_type": "Frobnicator"}',
        r"unknown-type\.json: unknown result type 'Frobnicator'",
    ),
    (
        "bad-fields.json",
        lambda good: b'{"result_type": "OperatingPoint", "fields": {"x": 1}}',
        r"bad-fields\.json: damaged or incomplete OperatingPoint document",
    ),
    (
        "latin1.json",
        lambda good: '{"a": "\xe9"}'.encode("latin-1"),
        r"latin1\.json: not valid JSON",
    ),
    (
        "truncated.parquet",
        lambda good: good[: len(good) // 2],
        r"truncated\.parquet: not a readable Parquet file",
    ),
    (
        "garbage.parquet",
        lambda good: bytes(range(256)) * 2,
        r"garbage\.parquet: not a readable Parquet file",
    ),
    ("empty.parquet", lambda good: b"", r"empty\.parquet: not a readable Parquet file"),
    ("plain.parquet", lambda good: good, r"plain\.parquet: a table without its result document"),
    ("x.txt", lambda good: b"hello", r"x\.txt: lspump reads back \.json and \.parquet results"),
]


@pytest.mark.parametrize("name,content,pattern", RESULT_FILES, ids=[c[0] for c in RESULT_FILES])
def test_damaged_result_file(tmp_path, name, content, pattern):
    f = tmp_path / name
    f.write_bytes(content(_parquet_bytes(tmp_path)))
    with pytest.raises(LspumpError, match=pattern):
        load_result(f)


def test_empty_folder_is_not_a_store(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(LspumpError, match="not a campaign store \\(no campaign.json\\)"):
        load_result(tmp_path / "d")


# ------------------------------------------------------------------ damaged campaign stores
STORE_SPEC = (
    '[campaign]\nparams = "thesis"\nsampler = "lhs"\nn = 8\nlevels = ["eig"]\nchunk_size = 4\n'
    "[vary]\nK_AG = { low = 1, high = 30 }\n"
)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    from lspump.campaign import parse_spec, run_campaign

    d = tmp_path_factory.mktemp("store") / "st"
    run_campaign(parse_spec(STORE_SPEC), d, engine="serial")
    return d


def _manifest(p, change):
    m = json.loads((p / "campaign.json").read_text())
    change(m)
    (p / "campaign.json").write_text(json.dumps(m))


DAMAGE = [
    (
        "manifest-garbage",
        lambda p: (p / "campaign.json").write_text("{garbage"),
        r"cannot read campaign\.json",
    ),
    (
        "manifest-empty",
        lambda p: (p / "campaign.json").write_text(""),
        r"cannot read campaign\.json",
    ),
    (
        "manifest-list",
        lambda p: (p / "campaign.json").write_text("[]"),
        r"campaign\.json is not an lspump campaign manifest",
    ),
    (
        "manifest-no-spec",
        lambda p: _manifest(p, lambda m: m.pop("spec")),
        r"campaign\.json is damaged or incomplete \('spec' missing\)",
    ),
    (
        "manifest-no-hash",
        lambda p: _manifest(p, lambda m: m.pop("spec_hash")),
        r"campaign\.json is damaged or incomplete \('spec_hash' missing\)",
    ),
    (
        "manifest-n-chunks-text",
        lambda p: _manifest(p, lambda m: m.update(n_chunks="two")),
        r"\('n_chunks' of the wrong type: 'two'\)",
    ),
    (
        "manifest-spec-damaged",
        lambda p: _manifest(p, lambda m: m.update(spec={"x": 1})),
        r"campaign spec record is incomplete or damaged",
    ),
]


@pytest.mark.parametrize("command", ["status", "report", "run"])
@pytest.mark.parametrize("case,damage,pattern", DAMAGE, ids=[c[0] for c in DAMAGE])
def test_damaged_store(tmp_path, cli, cli_error, store, command, case, damage, pattern):
    d = tmp_path / "st"
    shutil.copytree(store, d)
    damage(d)
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    if command == "run":
        (tmp_path / "c.toml").write_text(STORE_SPEC)
        before.append("c.toml")
        r = cli("campaign", "run", "c.toml", "--store", "st", "--engine", "serial")
    else:
        r = cli("campaign", command, "st")
    cli_error(r, "campaign store st", tmp_path, before)
    assert re.search(pattern, _line(r)), (pattern, _line(r))


def test_store_results_folder_removed_is_recomputed(tmp_path, store):
    """A user removed results/: status says 0 done, the next run computes everything again."""
    from lspump.campaign import CampaignStore, parse_spec, run_campaign

    d = tmp_path / "st"
    shutil.copytree(store, d)
    shutil.rmtree(d / "results")
    assert CampaignStore.open(d).status()["n_done"] == 0
    run = run_campaign(parse_spec(STORE_SPEC), d, engine="serial")
    assert run.n_computed == 8 and run.complete


def test_store_runs_log_with_garbage_bytes(tmp_path, store):
    from lspump.campaign import CampaignStore

    d = tmp_path / "st"
    shutil.copytree(store, d)
    with open(d / "runs.jsonl", "ab") as fh:
        fh.write(b"\xff\xfe not json\n[1, 2]\n")
    runs = CampaignStore.open(d).status()["runs"]
    assert len(runs) == 1 and runs[0]["n_computed"] == 8
