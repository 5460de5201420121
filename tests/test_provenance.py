"""Provenance of every saved result and the reports' table of contents: the record holds the
actual version, the solver's tolerances and the cited parameter table; JSON, Parquet, HTML and
figure files carry it; synthetic data is flagged; the contents links resolve to headings."""

import json
import re
import xml.etree.ElementTree as ET

import pandas as pd
import pytest

import lspump
from lspump.provenance import (
    figure_metadata,
    parameter_table,
    provenance,
    provenance_comment,
    read_provenance,
)
from lspump.report.html import html_page
from lspump.testbed import data, synthetic


def test_record_holds_version_date_solver_and_cited_parameters():
    ps = lspump.load_set("thesis-scenario2", {"margin": "22bar"})
    rec = provenance(ps, lspump.Solver(rtol=3e-7, atol=2e-8))
    assert rec["lspump_version"] == lspump.__version__
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", rec["created_utc"])
    assert rec["solver"]["rtol"] == 3e-7 and rec["solver"]["atol"] == 2e-8
    pset = rec["parameter_set"]
    assert pset["name"] == "thesis-scenario2" and pset["overrides"] == {"margin": "22bar"}
    by_key = {r["key"]: r for r in pset["values"]}
    assert by_key["area_factor_control"]["source"] == "Ch. 6.1 scenario 2"
    assert by_key["margin"]["value"] == pytest.approx(22e5)
    assert "override" in by_key["margin"]["source"]
    assert by_key["beta"]["unit"] == "Pa"
    assert rec["synthetic_data"] is False
    # bare Parameters: the values, no sources
    assert all(r["source"] is None for r in parameter_table(ps.params))


def test_synthetic_data_is_flagged():
    run = data.load_test_data(synthetic.synthetic_path())
    rec = provenance(data=run)
    assert rec["synthetic_data"] is True and rec["data"][0]["synthetic"] is True
    assert "SYNTHETIC" in provenance_comment(rec)


def _links_resolve(html: str) -> list[str]:
    ids = set(re.findall(r'<h[23] id="([^"]+)"', html))
    nav = re.search(r"<nav class=toc>(.*?)</nav>", html, re.S)
    assert nav, "no table of contents"
    links = re.findall(r'href="#([^"]+)"', nav.group(1))
    assert links and len(links) == len(ids)
    return [x for x in links if x not in ids]


def test_page_builder_contents_and_provenance():
    rec = provenance(lspump.load_set("thesis"), lspump.Solver(rtol=1e-7))
    body = "<h1>t</h1><h2>First</h2><h3>Sub</h3><h3>Sub</h3><h2>Second <b>x</b></h2>"
    page = html_page("t", body, rec)
    assert _links_resolve(page) == []
    assert page.count('id="sub"') == 1 and 'id="sub-2"' in page  # unique ids
    assert '<a href="#provenance">Provenance</a>' in page
    js = re.search(
        r'<script type="application/json" id="lspump-provenance">(.*?)</script>', page
    ).group(1)
    assert json.loads(js)["solver"]["rtol"] == 1e-7
    assert "App. C: Spool Valve Diameter" in page  # the parameter table with sources
    assert "SYNTHETIC DATA" not in page


@pytest.fixture(scope="module")
def validation():
    run = data.load_test_data(synthetic.synthetic_path()).slice(28.0, 32.0)
    return lspump.validate(lspump.load_set("table2"), run)


def test_validation_report_flags_synthetic_data(validation, tmp_path):
    path = lspump.write_validation_report(validation, tmp_path / "v.html")
    html = path.read_text(encoding="utf-8")
    assert _links_resolve(html) == []
    assert "<p class=synthetic>SYNTHETIC DATA" in html
    rec = read_provenance(path)
    assert rec["synthetic_data"] is True and rec["lspump_version"] == lspump.__version__
    assert rec["parameter_set"]["name"] == "table2"
    assert rec["solver"]["rtol"] == validation.sim.info["rtol"]
    assert "RMSE [kPa]" in html and "t_start [s]" in html  # units in the column heads


def test_cli_json_summary_and_parquet_carry_provenance(cli, tmp_path):
    r = cli(
        "simulate",
        "--params",
        "thesis",
        "--t-end",
        "0.2",
        "--rtol",
        "3e-7",
        "--set",
        "margin=21bar",
        "--summary",
        "s.json",
        "--out",
        "run.parquet",
        "--json",
    )
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)["provenance"]
    assert out["lspump_version"] == lspump.__version__
    assert out["command"] == "lspump simulate" and out["options"]["rtol"] == 3e-7
    assert out["solver"]["rtol"] == 3e-7 and out["solver"]["integrator"] in ("native", "casadi")
    assert out["parameter_set"]["overrides"] == {"margin": "21bar"}
    for f in ("s.json", "run.parquet"):
        rec = read_provenance(tmp_path / f)
        assert rec["solver"]["rtol"] == 3e-7 and rec["parameter_set"]["name"] == "thesis"
    assert len(pd.read_parquet(tmp_path / "run.parquet")) == 201  # still a plain table


def test_calibrated_set_starts_with_its_provenance(tmp_path):
    run = data.load_test_data(synthetic.synthetic_path()).slice(28.0, 30.0)
    res = lspump.calibrate(lspump.load_set("table2"), run, ["ls_droop"], max_nfev=1, thin=8)
    rec = provenance(lspump.load_set("table2"), data=run)
    path = res.write_toml(tmp_path / "cal.toml", rec)
    text = path.read_text()
    assert text.startswith(f"# written by lspump {lspump.__version__} on ")
    assert "SYNTHETIC" in text.splitlines()[2] or "SYNTHETIC" in text
    assert lspump.load_set(str(path)).name == "cal"  # still a loadable set


@pytest.mark.parametrize("fmt", ["png", "svg", "pdf"])
def test_figure_files_carry_lspump_and_parse(fmt, tmp_path):
    from lspump.plotting.common import save_figure

    fig = lspump.sweep(lspump.load_set("thesis-scenario2"), {"K_AG": [5.0, 12.0, 18.0]}).plot()
    rec = provenance(lspump.load_set("thesis-scenario2"))
    path = save_figure(fig, tmp_path / f"locus.{fmt}", provenance=rec)
    raw = path.read_bytes()
    line = f"lspump {lspump.__version__}; {rec['created_utc']}; parameter set thesis-scenario2"
    if fmt == "svg":
        root = ET.fromstring(raw)  # well-formed XML; the description in its RDF metadata
        assert root.tag.endswith("svg")
        texts = [el.text or "" for el in root.iter()]
        assert any(t.startswith(line) for t in texts), texts[:20]
        assert rec["created_utc"] in texts  # dc:date
    elif fmt == "pdf":
        assert raw.startswith(b"%PDF")
        assert b"/Creator (lspump " + lspump.__version__.encode() + b")" in raw
        assert b"/Subject (" + line.encode() in raw
    else:
        from PIL import Image

        with Image.open(path) as im:  # the PNG's text chunks, read back
            assert im.format == "PNG"
            assert im.text["Software"] == f"lspump {lspump.__version__}"
            assert im.text["Description"].startswith(line)
    assert figure_metadata(fmt, rec)


@pytest.mark.parametrize(
    "args",
    [
        ("trim", "--params", "thesis-scenario2"),
        ("linearize", "--params", "thesis"),
        ("df", "--params", "thesis-scenario2", "--case", "spool"),
        ("sweep", "--params", "thesis-scenario2", "--vary", "K_AG=5:15:3"),
        ("sensitivity", "--params", "thesis-scenario2"),
    ],
    ids=lambda a: a[0],
)
def test_every_json_result_of_the_cli_carries_provenance(cli, args):
    r = cli(*args, "--json")
    assert r.exit_code == 0, r.output
    rec = json.loads(r.stdout)["provenance"]
    assert rec["lspump_version"] == lspump.__version__
    assert rec["command"] == f"lspump {args[0]}" and rec["options"]["params"] == args[2]
    assert rec["parameter_set"]["name"] == args[2]
    assert {"key", "value", "unit", "source"} <= set(rec["parameter_set"]["values"][0])
    assert rec["synthetic_data"] is False


def test_figure_saved_without_a_record_still_names_lspump_and_the_date(tmp_path):
    from PIL import Image

    from lspump.plotting.common import new_figure, save_figure

    fig, ax = new_figure()
    ax.plot([0, 1], [0, 1])
    with Image.open(save_figure(fig, tmp_path / "f.png")) as im:
        desc = im.text["Description"]
    assert re.fullmatch(
        rf"lspump {re.escape(lspump.__version__)}; "
        r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ",
        desc,
    ), desc


def test_python_api_saves_carry_provenance(tmp_path):
    """``SimulationResult.save`` (Parquet) and ``.plot(directory)`` from Python carry the
    same record as the CLI: version, parameter values and the solver that ran."""
    import lspump
    from lspump.provenance import read_provenance

    r = lspump.simulate(lspump.load_set("thesis"), t_end=0.05)
    rec = read_provenance(r.save(tmp_path / "run.parquet"))
    assert rec["lspump_version"] == lspump.__version__
    assert rec["solver"]["integrator"] == r.solver["integrator"]
    values = {row["key"]: row["value"] for row in rec["parameter_set"]["values"]}
    assert values["K_AG"] == r.params.K_AG
    r.plot(tmp_path / "figs")
    from PIL import Image

    from lspump.provenance import provenance_line

    with Image.open(next((tmp_path / "figs").glob("*.png"))) as im:
        assert im.text["Software"] == f"lspump {lspump.__version__}"
        desc = im.text["Description"]
    line = provenance_line(r.provenance())
    assert desc.split(";")[0] == line.split(";")[0]  # version and parameter set
