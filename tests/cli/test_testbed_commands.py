"""lspump validate (and its report)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from lspump.cli import app
from lspump.testbed import data, synthetic

SHIPPED = synthetic.synthetic_path()


def test_cli_validate_json_and_report(tmp_path):
    d = data.load_test_data(SHIPPED).slice(0, 8.0)
    path = data.save_test_data(d, tmp_path / "short.parquet")
    r = CliRunner().invoke(
        app,
        [
            "validate",
            str(path),
            "--params",
            "table2",
            "--json",
            "--speed",
            "500rpm",
            "--report",
            str(tmp_path / "r.html"),
        ],
    )
    assert r.exit_code == 0, r.output
    js = json.loads(r.stdout)
    assert len(js["sets"]) == 4 and set(js["summary"]) == {"I", "D"}
    html = (tmp_path / "r.html").read_text()
    assert "data:image/png;base64," in html and '<img src="http' not in html
    bad = CliRunner().invoke(
        app, ["validate", str(path), "--params", "table2", "--set", "bta=2GPa"]
    )
    assert bad.exit_code == 2 and "error: unknown parameter 'bta'" in bad.output
