"""The campaign's result objects follow lspump's result protocol (as tests/test_results.py
checks for the others), and the HTML report is self-contained."""

import json

import pandas as pd
import pytest
from matplotlib.figure import Figure

from lspump.campaign import load_campaign, parse_spec, run_campaign
from lspump.io import json_text
from lspump.model import sets
from lspump.report.campaign import render_campaign, write_campaign_report
from lspump.results import Result
from lspump.stability.sensitivity import eigen_sensitivity

SPEC = """[campaign]
name = "protocol"
params = "thesis-scenario2"
sampler = "montecarlo"
n = 48
seed = 4
levels = ["eig", "df", "sim"]
[overrides]
K_AG = 12
[tolerance]
K_AG = { dist = "normal", rel_sd = 0.1 }
k_spool = { dist = "uniform", rel_half_width = 0.05 }
[sim]
fraction = 0.25
t_end = 1.5
"""


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    d = tmp_path_factory.mktemp("c") / "store"
    run = run_campaign(parse_spec(SPEC), d, engine="serial")
    return {
        "CampaignRun": run,
        "CampaignResult": load_campaign(d),
        "EigenSensitivity": eigen_sensitivity(sets.load_set("thesis")),
    }


@pytest.mark.parametrize("name", ["CampaignRun", "CampaignResult", "EigenSensitivity"])
def test_protocol(results, name):
    r = results[name]
    assert type(r).__name__ == name and isinstance(r, Result)
    text = r.to_json()
    assert text == json_text(r.to_dict())
    doc = json.loads(text)
    assert isinstance(doc, dict) and doc and "NaN" not in text
    assert r.summary().strip()
    assert isinstance(r.to_frame(), pd.DataFrame)
    figs = r.plot()
    figs = figs.values() if isinstance(figs, dict) else [figs]
    assert figs and all(isinstance(f, Figure) for f in figs)
    assert r._repr_html_().startswith("<pre>")


def test_tolerance_campaign_numbers_hang_together(results):
    res = results["CampaignResult"]
    s = res.numbers
    df = res.frame
    assert s.n_analysed == int(df["valid"].sum())
    assert s.n_unstable == int((df["valid"] & ~df["stable"].astype(bool)).sum())
    assert res.summary_dict["n_unstable"] == s.n_unstable  # the JSON layout of the same
    # K_AG = 12 is at the boundary (stable from ~11.8): a tolerance makes part of them hunt
    assert s.fraction_unstable is not None and 0 < s.fraction_unstable < 1
    un = df[~df["stable"].astype(bool)]
    assert (un["K_AG"] < 12.6).all()
    sim = df[df["sim_done"]]
    assert 5 <= len(sim) <= 20 and sim["sim_status"].eq("ok").all()
    cm = {(c.predictor, c.truth): c for c in res.confusion}
    assert cm[("eigenvalues", "simulation")].n == len(sim)
    assert res.first_order is not None and res.first_order[0].keys == ("K_AG", "k_spool")


def test_html_report_is_self_contained(results, tmp_path):
    import re

    from lspump import __version__
    from lspump.provenance import read_provenance
    from lspump.report.campaign import campaign_provenance

    res = results["CampaignResult"]
    rec = campaign_provenance(res)  # one record: both renderings carry the same date
    html = render_campaign(res, provenance=rec)
    assert html.startswith("<!doctype html>") and "Probability of hunting" in html
    assert "Tolerances" in html and "Wilson" in html and '<img src="data:image/png' in html
    assert 'src="http' not in html and 'href="http' not in html
    p = write_campaign_report(res, tmp_path / "r.html", provenance=rec)
    assert p.read_text() == html
    # table of contents: every link names a heading of the page
    ids = set(re.findall(r'<h[23] id="([^"]+)"', html))
    links = re.findall(
        r'href="#([^"]+)"', re.search(r"<nav class=toc>(.*?)</nav>", html, re.S).group(1)
    )
    assert links and set(links) == ids
    got = read_provenance(p)
    assert got["lspump_version"] == __version__
    assert got["parameter_set"]["name"] == res.spec.params
    assert got["solver"]["rtol"] == res.spec.sim.rtol
