"""The efficiency results follow the lspump result protocol (lspump.results.Result): to_dict
JSON-safe through the one JSON writer, summary text, to_frame a DataFrame, plot Figures built
without pyplot, _repr_html_ for notebooks."""

import json

import pandas as pd
import pytest
from matplotlib.figure import Figure

import lspump
from lspump.efficiency import CycleEfficiency, EnergyAccount, account, parse_cycle
from lspump.io import json_text
from lspump.results import Result

CYCLE = """\
[cycle]
name = "protocol"
source = "test"
dt = "1 ms"
[[phase]]
name = "a"
end = "0.2 s"
[[phase]]
name = "b"
end = "0.4 s"
[inputs.A_o]
points = [[0, 3.75e-5], [0.2, 3.75e-5], [0.21, 3e-5]]
"""


@pytest.fixture(scope="module")
def results():
    p = lspump.load("thesis")
    sim = lspump.simulate(p, t_end=0.2, x0=lspump.trim(p).state, dt_save=1e-3)
    return {
        "EnergyAccount": account(sim),
        "CycleEfficiency": lspump.efficiency.cycle_efficiency(p, parse_cycle(CYCLE)),
    }


@pytest.mark.parametrize("name", ["EnergyAccount", "CycleEfficiency"])
def test_protocol(results, name):
    r = results[name]
    assert type(r).__name__ == name and isinstance(r, Result)
    text = r.to_json()
    assert text == json_text(r.to_dict())
    doc = json.loads(text)
    assert "NaN" not in text and "Infinity" not in text
    assert {"energy_in_j", "energy_out_j", "efficiency", "losses_j", "balance_error"} <= set(doc)
    assert isinstance(r.summary(), str) and "efficiency" in r.summary()
    df = r.to_frame()
    assert isinstance(df, pd.DataFrame) and df.columns[0] == "t [s]" and "out [W]" in df
    figs = r.plot()
    assert set(figs) == {"power", "losses", "energy"}
    assert all(isinstance(f, Figure) for f in figs.values())
    html = r._repr_html_()
    assert html.startswith("<pre>") and "</pre>" in html


def test_plotting_leaves_pyplot_alone(results, tmp_path):
    import matplotlib
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend()
    before = plt.get_fignums()
    results["CycleEfficiency"].plot(tmp_path / "figs")
    assert plt.get_fignums() == before and matplotlib.get_backend() == backend
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "energy.png",
        "losses.png",
        "power.png",
    ]


def test_types(results):
    assert isinstance(results["CycleEfficiency"], EnergyAccount)
    assert isinstance(results["CycleEfficiency"], CycleEfficiency)


def test_an_open_cycle_is_flagged():
    """A short cycle that does not return to its start state (the FCV closes halfway: the
    pressures and the stored energy rise) carries a note, in the JSON and the summary; the
    shipped cycles, which return, carry none."""
    from pathlib import Path

    from lspump.efficiency.cycle import load_cycle, parse_cycle
    from lspump.efficiency.run import cycle_efficiency

    text = """\
[cycle]
name = "open"
source = "test"
params = "thesis"
dt = "1 ms"

[inputs.A_o]
unit = "mm^2"
points = [[0, 37.5], [0.1, 37.5], [0.11, 5], [0.3, 5]]

[inputs.omega_p]
value = "1500 rpm"
"""
    res = cycle_efficiency(lspump.load("thesis"), parse_cycle(text, source="open.toml"))
    stored = sum(res.totals["stored_change"].values())
    assert abs(stored) > 0.01 * res.totals["energy_in"]
    (note,) = res.to_dict()["notes"]
    assert "does not end in its start state" in note and "note: " in res.summary()
    duty = Path(__file__).resolve().parents[2] / "examples" / "cycles" / "duty_step_ramp.toml"
    assert cycle_efficiency(lspump.load("thesis"), load_cycle(duty)).to_dict()["notes"] == []
