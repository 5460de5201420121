"""Bad system files and bad component keys (issue 17, "Bad input"): each case one mistake, run
as ``lspump simulate --system FILE --out run.parquet`` (or ``system show``, ``sweep``): exit
status 2, one stderr line ``error: ...`` naming the file, the table and the key (with the
nearest name where there is one), no traceback, nothing written."""

from __future__ import annotations

import re

import pytest

HEAD = '[system]\npump = "thesis"\n'
LINE = '[ls_line]\nvolume = "0.05 L"\nnozzle_diameter = "0.8 mm"\nbleed_diameter = 0\n'
CYL = '[section.cylinder]\nbore = "50 mm"\nrod = "30 mm"\nstroke = "1 m"\nmass = "500 kg"\n'
SEC = '[[section]]\nname = "boom"\narea = "10 mm^2"\n' + CYL
MOTOR = '[section.motor]\nV_L = "0.1 L"\nV_m = 3e-6\nb_m = 0.01\nJ_m = 0.05\n'

# (id, file text, types needed, regex the error line must match after "error: ")
FILE_CASES = [
    (
        "pre compensator set to 0",
        HEAD
        + SEC.replace(
            'area = "10 mm^2"\n', 'area = "10 mm^2"\ncompensator = "pre"\ncompensator_setting = 0\n'
        ),
        (),
        r"boom\.compensator_setting = 0 Pa must be > 0 with a pre compensator",
    ),
    (
        "cut-off switching position 0",
        HEAD + '[pressure_cutoff]\nsetting = "250 bar"\nlap = 0\n',
        (),
        r"\[pressure_cutoff\] lap: .*(must be > 0|outside)",
    ),
    (
        "load not a table",
        HEAD + '[[section]]\nname = "boom"\narea = "10 mm^2"\ncylinder = 5\n',
        (),
        r"sys\.toml: \[section boom\] cylinder: must be a table \[section\.cylinder\]",
    ),
    (
        "pump option not a boolean",
        HEAD + "[pump]\nspool_displacement = 1\n",
        (),
        r"sys\.toml: \[pump\] spool_displacement: must be one of True, False, got 1",
    ),
    (
        "unknown table",
        HEAD + "[ls_lin]\nvolume = 1\n",
        (),
        r"sys\.toml: \[ls_lin\]: unknown table \(did you mean ls_line\?\); tables: \[system\]",
    ),
    (
        "unknown key",
        HEAD + LINE.replace("nozzle_diameter", "nozle_diameter"),
        ("ls_line",),
        r"sys\.toml: \[ls_line\] nozle_diameter: unknown key \(did you mean nozzle_diameter\?\)",
    ),
    (
        "unknown load table",
        HEAD + SEC.replace("section.cylinder", "section.cylindr"),
        ("section",),
        r"\[section boom\] cylindr: unknown load table \[section\.cylindr\] \(did you mean "
        r"cylinder\?\)",
    ),
    (
        "unknown load key",
        HEAD + SEC.replace("bore =", "bor ="),
        ("section", "cylinder"),
        r"\[section boom\] bor: unknown key \(did you mean bore\?\)",
    ),
    (
        "unknown load name",
        HEAD + '[[section]]\nname = "boom"\narea = 1e-5\nload = "pump"\n',
        ("section",),
        r"\[section boom\] load: unknown load 'pump'",
    ),
    (
        "missing required",
        HEAD + LINE.replace('volume = "0.05 L"\n', ""),
        ("ls_line",),
        r"sys\.toml: \[ls_line\] volume: missing required parameter",
    ),
    (
        "missing required in the load",
        HEAD + SEC.replace('mass = "500 kg"\n', ""),
        ("section", "cylinder"),
        r"\[section boom\] mass: missing required parameter",
    ),
    (
        "two loads on one section",
        HEAD + SEC + MOTOR,
        ("section",),
        r"\[section boom\] motor: two loads on one section \(\[section\.cylinder\] and "
        r"\[section\.motor\]\)",
    ),
    (
        "load key and another load table",
        HEAD + SEC.replace('area = "10 mm^2"\n', 'area = "10 mm^2"\nload = "motor"\n'),
        ("section",),
        r"\[section boom\] load: load = 'motor' but the load table is "
        r"\[section\.cylinder\]: two loads",
    ),
    (
        "a section without a load",
        HEAD + '[[section]]\nname = "boom"\narea = 1e-5\n',
        ("section",),
        r"\[section boom\]: no load: give one of \[section\.cylinder\]",
    ),
    (
        "compensator without a section",
        HEAD + '[compensator]\nsetting = "6 bar"\n',
        (),
        r"sys\.toml: \[compensator\]: a compensator belongs to a section",
    ),
    (
        "compensator in [system]",
        HEAD + 'compensator = "pre"\n',
        (),
        r"sys\.toml: \[system\] compensator: a compensator belongs to a section",
    ),
    (
        "a load outside a section",
        HEAD + "[cylinder]\nbore = 0.05\n",
        (),
        r"\[cylinder\]: a cylinder load belongs to a section",
    ),
    (
        "duplicate section name",
        HEAD + SEC + SEC.replace("bore", "bore"),
        ("section",),
        r"\[section\] name: duplicate name 'boom'",
    ),
    (
        "section named as a component",
        HEAD + LINE + SEC.replace('"boom"', '"ls_line"'),
        ("section", "ls_line"),
        r"\[section\] name: duplicate name 'ls_line' \(also the "
        r"\[ls_line\] table\)",
    ),
    (
        "section without a name",
        HEAD + "[[section]]\narea = 1e-5\n" + CYL,
        ("section",),
        r"\[section\] name: section 1 has no name",
    ),
    (
        "outside the physical range",
        HEAD + LINE.replace('"0.05 L"', "-1"),
        ("ls_line",),
        r"sys\.toml: \[ls_line\] volume: .*outside the physical range",
    ),
    (
        "unit of another dimension",
        HEAD + LINE.replace('"0.8 mm"', '"250 bar"'),
        ("ls_line",),
        r"\[ls_line\] nozzle_diameter: .*bar",
    ),
    (
        "entry with an unknown field",
        HEAD + LINE.replace('"0.8 mm"', '{ value = 0.8, unti = "mm" }'),
        ("ls_line",),
        r"\[ls_line\] nozzle_diameter: unknown field 'unti' \(did you mean unit\?\)",
    ),
    (
        "not a number",
        HEAD + LINE.replace('"0.8 mm"', "true"),
        ("ls_line",),
        r"\[ls_line\] nozzle_diameter: expected a number",
    ),
    (
        "bad integer option",
        HEAD + "[hose]\nlength = 2\ninner_diameter = 0.012\nsegments = 0\n",
        ("hose",),
        r"\[hose\] segments: must be a whole number in 1 \.\. \d+, got 0",
    ),
    (
        "bad choice option",
        HEAD + SEC.replace('area = "10 mm^2"\n', 'area = "10 mm^2"\ncompensator = "mid"\n'),
        ("section",),
        r"\[section boom\] compensator: 'mid' is not one of 'none', 'pre', 'post'",
    ),
    ("no [system]", LINE, (), r"sys\.toml: no \[system\] table"),
    ("no pump", '[system]\nname = "x"\n', (), r"sys\.toml: \[system\] pump: missing"),
    (
        "unknown [system] key",
        '[system]\npump = "thesis"\npmp = "x"\n',
        (),
        r"\[system\] pmp: unknown key \(did you mean pump\?\)",
    ),
    (
        "unknown pump set",
        '[system]\npump = "thesiss"\n',
        (),
        r"\[system\] pump: unknown parameter set 'thesiss'",
    ),
    ("not TOML", "[system\npump = 1\n", (), r"sys\.toml:1: not valid TOML"),
]


@pytest.mark.parametrize(
    "text,types,pattern", [c[1:] for c in FILE_CASES], ids=[c[0] for c in FILE_CASES]
)
def test_bad_system_file_exit_2_one_line_nothing_written(
    tmp_path, cli, cli_error, text, types, pattern
):
    f = tmp_path / "sys.toml"
    f.write_text(text)
    r = cli("simulate", "--system", f, "--t-end", "0.1", "--out", "run.parquet")
    cli_error(r, "", tmp_path, ["sys.toml"])
    line = r.stderr.strip().splitlines()[-1]
    assert re.search(pattern, line), (pattern, line)
    assert "system file" in line or "sys.toml" in line
    r2 = cli("system", "show", f, "--json")  # the same error from the reader itself
    cli_error(r2, "", tmp_path, ["sys.toml"])
    assert re.search(pattern, r2.stderr.strip().splitlines()[-1])


# (id, arguments after the system file, types needed, regex)
OPTION_CASES = [
    (
        "set on a component the system lacks",
        ("--set", "boom.mass=1"),
        ("ls_line",),
        r"--set boom\.mass: the system has no component 'boom'; its components: pump, fcv, "
        r"motor, ls_line",
    ),
    (
        "set a near-miss component",
        ("--set", "lsline.volume=1"),
        ("ls_line",),
        r"no component 'lsline' \(did you mean ls_line\?\)",
    ),
    (
        "set an unknown key",
        ("--set", "ls_line.nozzle_diam=1"),
        ("ls_line",),
        r"ls_line \(ls_line\) has no parameter 'nozzle_diam' \(did you mean nozzle_diameter\?\)",
    ),
    (
        "set outside the physical range",
        ("--set", "ls_line.volume=-1"),
        ("ls_line",),
        r"ls_line\.volume.*outside the physical range",
    ),
    (
        "set a unit of another dimension",
        ("--set", "ls_line.volume=3bar"),
        ("ls_line",),
        r"ls_line\.volume",
    ),
    (
        "set a thesis component",
        ("--set", "motor.V_L=1"),
        ("ls_line",),
        r"motor\.V_L: the thesis's motor takes its values from the parameter set",
    ),
    (
        "set an empty component key",
        ("--set", ".volume=1"),
        (),
        r"--set '\.volume=1': a component key is COMPONENT\.KEY",
    ),
]


@pytest.mark.parametrize(
    "extra,types,pattern", [c[1:] for c in OPTION_CASES], ids=[c[0] for c in OPTION_CASES]
)
def test_bad_component_option_exit_2(tmp_path, cli, cli_error, extra, types, pattern):
    f = tmp_path / "sys.toml"
    f.write_text(HEAD + LINE)
    r = cli("simulate", "--system", f, "--t-end", "0.1", "--out", "run.parquet", *extra)
    cli_error(r, "", tmp_path, ["sys.toml"])
    line = r.stderr.strip().splitlines()[-1]
    assert re.search(pattern, line), (pattern, line)


def test_component_key_on_a_set_without_components(tmp_path, cli, cli_error):
    r = cli("trim", "--params", "thesis", "--set", "ls_line.volume=1e-5")
    cli_error(r, "ls_line.volume: this parameter set has no components", tmp_path, [])


def test_plain_system_file_has_no_component_to_set(tmp_path, cli, cli_error):
    f = tmp_path / "sys.toml"
    f.write_text(HEAD)
    r = cli("trim", "--system", f, "--set", "boom.mass=1")
    cli_error(r, "--set boom.mass: the system", tmp_path, ["sys.toml"])
    assert "no component 'boom'" in r.stderr


def test_system_file_not_found(tmp_path, cli, cli_error):
    r = cli("trim", "--system", "nosuch.toml")
    cli_error(r, "system file nosuch.toml: not found", tmp_path, [])


def test_system_with_params(tmp_path, cli, cli_error):
    f = tmp_path / "sys.toml"
    f.write_text(HEAD)
    r = cli("simulate", "--system", f, "--params", "thesis", "--out", "run.parquet")
    cli_error(r, "--params exclude each other", tmp_path, ["sys.toml"])


def test_sweep_vary_on_a_component_the_system_lacks(tmp_path, cli, cli_error):
    f = tmp_path / "sys.toml"
    f.write_text(HEAD + LINE)
    r = cli("sweep", "--system", f, "--vary", "boom.mass=1:2:2", "--out", "s.csv")
    cli_error(r, "--vary boom.mass: the system has no component 'boom'", tmp_path, ["sys.toml"])
    r = cli("continuation", "--system", f, "--vary", "ls_line.volum=1e-5:2e-5")
    cli_error(r, "has no parameter 'volum' (did you mean volume?)", tmp_path, ["sys.toml"])


def test_campaign_spec_errors_name_the_table_and_key(tmp_path):
    from lspump.campaign.spec import parse_spec
    from lspump.errors import LspumpError

    (tmp_path / "sys.toml").write_text(HEAD + LINE)
    body = '\nsampler = "grid"\n[vary]\n'
    cases = [
        (
            '[campaign]\nsystem = "sys.toml"\nparams = "thesis"'
            + body
            + "K_AG = { values = [1.0, 2.0] }\n",
            r"\[campaign\] system: give either params .* or system",
        ),
        (
            '[campaign]\nsystem = "sys.toml"' + body + '"boom.mass" = { values = [1.0, 2.0] }\n',
            r"\[vary\] boom\.mass: the system has no component 'boom'",
        ),
        (
            '[campaign]\nsystem = "sys.toml"'
            + body
            + '"ls_line.volum" = { values = [1e-5, 2e-5] }\n',
            r"\[vary\] ls_line\.volum: component ls_line \(ls_line\) has no parameter 'volum'",
        ),
        (
            '[campaign]\nsystem = "sys.toml"'
            + body
            + '"ls_line.volume" = { values = [-1.0, 2e-5] }\n',
            r"\[vary\] ls_line\.volume\.values: .*outside the physical range",
        ),
        (
            '[campaign]\nparams = "thesis"'
            + body
            + '"ls_line.volume" = { values = [1e-5, 2e-5] }\n',
            r"\[vary\] ls_line\.volume: ls_line\.volume: the parameter set has no components",
        ),
        (
            '[campaign]\nsystem = "none.toml"' + body + "K_AG = { values = [1.0, 2.0] }\n",
            r"\[campaign\] system: system file .*none\.toml: not found",
        ),
    ]
    for text, pattern in cases:
        with pytest.raises(LspumpError) as e:
            parse_spec(text, source="c.toml", base_dir=tmp_path)
        assert re.search(pattern, str(e.value)), (pattern, str(e.value))
        assert "\n" not in str(e.value)
