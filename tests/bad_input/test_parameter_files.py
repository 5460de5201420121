"""Bad parameter files: every problem is an LspumpError naming the file, the table and key,
and what was expected; through the CLI, exit status 2 with one line."""

import pytest

from lspump.errors import LspumpError
from lspump.model.sets import load_set

GOOD_HEAD = '[meta]\nname = "mine"\nbase = "thesis"\n'

# (file text or bytes, needle that the message must contain)
CASES = {
    "value-is-list": (
        GOOD_HEAD + "[parameters]\nbeta = [1, 2]\n",
        "[parameters] beta: expected a number",
    ),
    "value-is-bool": (GOOD_HEAD + "[parameters]\nN = true\n", "[parameters] N: expected a number"),
    "table-value-is-bool": (
        GOOD_HEAD + "[parameters]\nN = { value = true }\n",
        "value must be a number",
    ),
    "table-value-is-string": (
        GOOD_HEAD + '[parameters]\nmargin = { value = "21", unit = "bar" }\n',
        "value must be a number",
    ),
    "parameters-is-string": (
        'parameters = "margin=21bar"\n' + GOOD_HEAD,
        "'parameters' must be a table",
    ),
    "meta-is-number": ("meta = 5\n[parameters]\nmargin = 1\n", "'meta' must be a table"),
    "derive-is-list": ("derive = [1]\n" + GOOD_HEAD, "'derive' must be a table"),
    "key-in-wrong-table": (GOOD_HEAD + "margin = 21\n", "[meta] has an unknown key 'margin'"),
    "integer-unit": (
        GOOD_HEAD + "[parameters]\nmargin = { value = 21, unit = 5 }\n",
        "unit must be a text",
    ),
    "unknown-unit": (
        GOOD_HEAD + '[parameters]\nmargin = { value = 21, unit = "barr" }\n',
        "unknown unit 'barr'",
    ),
    "wrong-dimension": (
        GOOD_HEAD + '[parameters]\nV_L = { value = 2, unit = "bar" }\n',
        "is a Pa unit",
    ),
    "missing-value": (
        GOOD_HEAD + '[parameters]\nmargin = { unit = "bar" }\n',
        "margin: has no 'value'",
    ),
    "unknown-entry-field": (
        GOOD_HEAD + '[parameters]\nmargin = { value = 21, unit = "bar", sorce = "x" }\n',
        "unknown field(s) ['sorce']",
    ),
    "source-not-text": (
        GOOD_HEAD + '[parameters]\nmargin = { value = 21, unit = "bar", source = 3 }\n',
        "source must be a text",
    ),
    "unparsable-text": (
        GOOD_HEAD + '[parameters]\nmargin = "twenty bar"\n',
        "cannot parse 'twenty bar'",
    ),
    "unknown-key": (
        GOOD_HEAD + "[parameters]\nmargn = 1\n",
        "unknown parameter 'margn'; did you mean margin",
    ),
    "inf-value": (
        GOOD_HEAD + "[parameters]\nbeta = inf\n",
        "parameter beta (fluid bulk modulus) is inf",
    ),
    "nan-value": (
        GOOD_HEAD + "[parameters]\nbeta = nan\n",
        "parameter beta (fluid bulk modulus) is nan",
    ),
    "negative-mass": (
        GOOD_HEAD + "[parameters]\nm_spool = -1\n",
        "m_spool (PDFCV spool mass) must be > 0 kg",
    ),
    "fractional-pistons": (
        GOOD_HEAD + "[parameters]\nN = 9.5\n",
        "N (number of pistons) must be a whole number",
    ),
    "absurd-bulk-modulus": (
        GOOD_HEAD + "[parameters]\nbeta = 1e300\n",
        "outside the physical range",
    ),
    "unknown-table": (
        GOOD_HEAD + "[params]\nmargin = 1\n",
        "unknown table(s) or top-level key(s) ['params']",
    ),
    "unknown-meta-key": ('[meta]\nbse = "thesis"\n', "unknown key 'bse'; did you mean 'base'"),
    "meta-value-not-text": (GOOD_HEAD + "title = 3\n", "[meta] title must be a text"),
    "meta-load-model": (
        GOOD_HEAD + 'load_model = "pump"\n',
        "load_model = 'pump'; use 'motor' or 'testbed'",
    ),
    "parameter-load-model": (
        GOOD_HEAD + '[parameters]\nload_model = "pump"\n',
        "'pump' is not one of motor, testbed",
    ),
    "derive-other-key": (
        GOOD_HEAD + "[derive]\nx_p = { control_pressure = 1e6 }\n",
        "[derive] x_p: only y_p can be derived",
    ),
    "derive-not-table": (GOOD_HEAD + "[derive]\ny_p = 3\n", "[derive] y_p must be a table"),
    "derive-no-pressure": (
        GOOD_HEAD + '[derive]\ny_p = { unit = "Pa" }\n',
        "[derive] y_p must be a table",
    ),
    "derive-integer-unit": (
        GOOD_HEAD + "[derive]\ny_p = { control_pressure = 1e6, unit = 1 }\n",
        "[derive] y_p unit must be a text",
    ),
    "derive-impossible": (
        GOOD_HEAD + "[derive]\ny_p = { control_pressure = 1e9 }\n",
        "[derive] y_p",
    ),
    "no-base-incomplete": (
        '[meta]\nname = "x"\n[parameters]\nmargin = 1e6\n',
        "missing parameter(s) d, k_spool",
    ),
    "empty-file": ("", "missing parameter(s)"),
    "toml-syntax": (GOOD_HEAD + "[parameters]\nmargin = = 1\n", "not valid TOML"),
    "not-utf8": (b'[meta]\nname = "caf\xe9"\n', "not UTF-8 text (byte"),
    "unknown-base-name": ('[meta]\nbase = "thesys"\n', "unknown parameter set 'thesys'"),
    "missing-base-file": ('[meta]\nbase = "nowhere.toml"\n', "nowhere.toml: not found"),
    "base-is-itself": ('[meta]\nbase = "mine.toml"\n', "'base' chain is circular"),
}


def _write(tmp_path, content):
    f = tmp_path / "mine.toml"
    if isinstance(content, bytes):
        f.write_bytes(content)
    else:
        f.write_text(content)
    return f


@pytest.mark.parametrize("case", sorted(CASES))
def test_api_error_names_file_and_problem(tmp_path, case):
    content, needle = CASES[case]
    f = _write(tmp_path, content)
    with pytest.raises(LspumpError) as e:
        load_set(f)
    assert needle in str(e.value), str(e.value)
    assert str(f.name) in str(e.value) or "nowhere" in needle


@pytest.mark.parametrize("case", sorted(CASES))
def test_cli_exit_2_one_line(tmp_path, cli, cli_error, case):
    content, needle = CASES[case]
    f = _write(tmp_path, content)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    cli_error(cli("trim", "--params", f), needle, tmp_path, before)


def test_base_cycle_between_two_files(tmp_path):
    (tmp_path / "a.toml").write_text('[meta]\nbase = "b.toml"\n')
    (tmp_path / "b.toml").write_text('[meta]\nbase = "a.toml"\n')
    with pytest.raises(
        LspumpError, match=r"'base' chain is circular \(.*a.toml -> .*b.toml -> .*a.toml\)"
    ):
        load_set(tmp_path / "a.toml")


def test_folder_and_missing_file(tmp_path):
    (tmp_path / "dir.toml").mkdir()
    with pytest.raises(LspumpError, match="is a folder"):
        load_set(tmp_path / "dir.toml")
    with pytest.raises(LspumpError, match="not found"):
        load_set(tmp_path / "none.toml")


def test_base_relative_to_the_including_file(tmp_path):
    sub = tmp_path / "sets"
    sub.mkdir()
    (sub / "base.toml").write_text('[meta]\nbase = "thesis"\n[parameters]\nmargin = "22 bar"\n')
    (sub / "top.toml").write_text('[meta]\nbase = "base.toml"\n[parameters]\nK_AG = 5\n')
    p = load_set(sub / "top.toml").params
    assert p.margin == pytest.approx(2.2e6) and p.K_AG == 5.0
