"""Every result type follows one protocol (lspump.results.Result): to_dict() is JSON-safe and
goes through the one JSON writer, summary() is text, to_frame() a DataFrame, plot() Figure(s)
built without pyplot, _repr_html_ for notebooks."""

import json

import pandas as pd
import pytest
from matplotlib.figure import Figure

import lspump
from lspump.io import json_text
from lspump.reduce import reduce_linear, root_locus, routh_hurwitz
from lspump.results import Result
from lspump.testbed import data, metrics, simulation, synthetic
from lspump.testbed.calibration import calibrate


@pytest.fixture(scope="module")
def results():
    p = lspump.load_set("thesis")
    op = lspump.trim(p)
    s2 = lspump.trim(lspump.load("thesis-scenario2"))
    G = lspump.loop_transfer(s2, "spool")
    a = lspump.analyze(G, lspump.saturation_for(G))
    run = data.load_test_data(synthetic.synthetic_path()).slice(28.0, 32.0)
    t2 = lspump.load_set("table2")
    s2p = lspump.load_set("thesis-scenario2")
    orbit = lspump.find_orbit(s2p)
    bif = lspump.bifurcation_study(
        s2p, "K_AG", 11.7, 12.2, n_overlay=2, t_sim=0.5, max_cycle_points=3
    )
    return {
        "PeriodicOrbit": orbit,
        "ContinuationResult": bif.continuation,
        "BifurcationStudy": bif,
        "Scoreboard": lspump.scoreboard(
            [
                ("thesis", {"base": "thesis"}),
                ("area 0.4", {"base": "thesis", "area_factor_control": 0.4}),
            ],
            workers=1,
        ),
        "HarmonicBalanceResult": lspump.harmonic_balance(s2p, 1, guess=orbit),
        "SimulationResult": lspump.simulate(p, t_end=0.2),
        "OperatingPoint": op,
        "Linearization": lspump.linearize(p, op),
        "LoopTransfer": G,
        "DescribingFunctionAnalysis": a,
        "Verification": lspump.verify(a, t_end=0.5),
        "LinearComparison": lspump.compare_linear_nonlinear(op, t_end=0.2),
        "SweepResult": lspump.sweep(p, {"K_AG": [1.0, 5.0]}),
        "Study": lspump.run_study("scenario1", t_end=0.5),
        "TestData": run,
        "TestSimulation": simulation.simulate_test(t2, run),
        "ValidationResult": metrics.validate(t2, run),
        "CalibrationResult": calibrate(t2, run, ["ls_droop"], max_nfev=1, thin=8),
        "LinearReduction": reduce_linear(s2p, 4),
        "RootLocus": root_locus(s2p, {"K_AG": (5.0, 15.0)}, n=11),
        "RouthHurwitz": routh_hurwitz(s2p, ["K_AG"], order=2),
    }


NAMES = [
    "PeriodicOrbit",
    "ContinuationResult",
    "BifurcationStudy",
    "Scoreboard",
    "HarmonicBalanceResult",
    "SimulationResult",
    "OperatingPoint",
    "Linearization",
    "LoopTransfer",
    "DescribingFunctionAnalysis",
    "Verification",
    "LinearComparison",
    "SweepResult",
    "Study",
    "TestData",
    "TestSimulation",
    "ValidationResult",
    "CalibrationResult",
    "LinearReduction",
    "RootLocus",
    "RouthHurwitz",
]


@pytest.mark.parametrize("name", NAMES)
def test_protocol(results, name):
    r = results[name]
    assert type(r).__name__ == name and isinstance(r, Result)
    text = r.to_json()
    assert text == json_text(r.to_dict())
    doc = json.loads(text)  # strict JSON: no NaN/Infinity tokens
    assert isinstance(doc, dict) and doc
    assert "NaN" not in text and "Infinity" not in text
    s = r.summary()
    assert isinstance(s, str) and s.strip()
    assert isinstance(r.to_frame(), pd.DataFrame)
    figs = r.plot()
    figs = figs.values() if isinstance(figs, dict) else [figs]
    assert figs and all(isinstance(f, Figure) for f in figs)
    html = r._repr_html_()
    assert html.startswith("<pre>") and "</pre>" in html


def test_plotting_leaves_pyplot_alone(results):
    import matplotlib
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend()
    before = plt.get_fignums()
    results["SimulationResult"].plot()
    results["DescribingFunctionAnalysis"].plot()
    assert plt.get_fignums() == before and matplotlib.get_backend() == backend


def _numeric(text: str) -> bool:
    t = text.replace("−", "-").replace("$", "").replace("\\mathdefault{", "").replace("}", "")
    t = t.replace("^", "e").replace("{", "").replace("\\times", "").strip()
    try:
        float(t.replace(" ", ""))
        return True
    except ValueError:
        return bool(t) and t[0].isdigit()


def _axis_problems(fig) -> list[str]:
    """Axes of ``fig`` showing numbers without a unit in brackets in their label (colour bars
    included: their label is on their long axis)."""
    fig.draw_without_rendering()  # fills the tick labels
    bad = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for which, label, ticks in (
            ("x", ax.get_xlabel(), ax.get_xticklabels()),
            ("y", ax.get_ylabel(), ax.get_yticklabels()),
        ):
            shown = [t.get_text() for t in ticks if t.get_visible() and t.get_text()]
            if not any(_numeric(s) for s in shown):
                continue  # no numbers on this axis (hidden by a shared axis, or categories)
            if not ("[" in label and "]" in label):
                title = ax.get_title() or fig.get_suptitle()
                bad.append(f"{which} axis of {title!r}: label {label!r}")
    return bad


@pytest.mark.parametrize("name", NAMES)
def test_every_axis_and_colour_bar_has_a_unit(results, name):
    figs = results[name].plot()
    for f in figs.values() if isinstance(figs, dict) else [figs]:
        assert _axis_problems(f) == []
