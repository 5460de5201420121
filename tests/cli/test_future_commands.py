"""``lspump reduce``, ``routh``, ``phase-plane``, ``rlocus``: the JSON contracts, figures written
only on success, one-line errors with exit status 2 for bad input."""

import json

import pytest


def test_reduce_balanced_json(cli):
    r = cli("reduce", "--params", "thesis-scenario2", "--order", "6", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert {"order", "method", "eigenvalues", "hankel_singular_values", "error"} <= set(d)
    assert d["order"] == 6 and d["method"] == "balanced" and len(d["eigenvalues"]) == 6
    assert all(len(e) == 2 for e in d["eigenvalues"])
    hsv = d["hankel_singular_values"]
    assert hsv == sorted(hsv, reverse=True) and len(hsv) == 6  # stable part: 8 - 2 unstable
    assert 0 < d["error"]["hinf_rel"] < 1e-3
    assert d["provenance"]["command"] == "lspump reduce"


def test_reduce_modal_and_plot(cli, tmp_path):
    f = tmp_path / "bode.png"
    r = cli("reduce", "--order", "4", "--method", "modal", "--plot", f)
    assert r.exit_code == 0, r.output
    assert "modal truncation" in r.stdout and f.stat().st_size > 1000


@pytest.mark.slow
def test_reduce_singular_perturbation_json(cli):
    r = cli(
        "reduce",
        "--order",
        "6",
        "--method",
        "singular-perturbation",
        "--scenarios",
        "thesis-scenario2",
        "--json",
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["method"] == "singular-perturbation" and d["order"] == 6
    assert d["hankel_singular_values"] is None and len(d["eigenvalues"]) == 6
    e = d["error"]
    assert {"hinf_rel", "nrms", "frequency_rel", "p2p_rel"} <= set(e)
    assert 0 <= e["hinf_rel"] < 0.05 and e["nrms"] < 2e-3
    assert abs(e["frequency_rel"]["thesis-scenario2"]) < 0.01
    assert abs(e["p2p_rel"]["thesis-scenario2"]) < 0.01
    assert e["hunting"]["thesis-scenario2"] == "kept"


def test_routh_json(cli):
    r = cli(
        "routh",
        "--params",
        "thesis-scenario2",
        "--symbols",
        "K_AG",
        "--order",
        "2",
        "--grid",
        "5",
        "--json",
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["order"] == 2 and d["symbols"] == ["K_AG"] and len(d["coefficients"]) == 3
    assert d["conditions"] == ["b0 > 0", "b1 > 0", "b2 > 0"]
    assert d["check"]["agree"] == 5 and d["check"]["disagree"] == 0


def test_routh_text_and_range(cli, tmp_path):
    f = tmp_path / "routh.png"
    r = cli(
        "routh",
        "--symbols",
        "area_factor_control",
        "--order",
        "6",
        "--grid",
        "6",
        "--range",
        "area_factor_control=0.2:1.2",
        "--plot",
        f,
    )
    assert r.exit_code == 0, r.output
    assert "Routh-Hurwitz on the order-6 reduction" in r.stdout and "0 disagree" in r.stdout
    assert f.exists()


def test_rlocus_json_and_plot(cli, tmp_path):
    f = tmp_path / "rl.svg"
    r = cli(
        "rlocus",
        "--params",
        "thesis",
        "--vary",
        "K_SVA=1e-7:1e-6:11",
        "--vary",
        "k_spool=1e4:1e5:6",
        "--plot",
        f,
        "--json",
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert [lc["key"] for lc in d["loci"]] == ["K_SVA", "k_spool"]
    (c,) = d["loci"][0]["crossings"]
    assert c["value"] == pytest.approx(4.072e-7, rel=1e-3) and c["direction"] == "stabilising"
    assert f.exists()


def test_phase_plane_json(cli):
    r = cli(
        "phase-plane", "--params", "thesis-scenario2", "--grid", "7", "--t-full", "0.4", "--json"
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["states"] == ["x1", "x6"] and d["equilibria"][0]["type"] == "stable focus"
    assert d["limit_cycle"] is None


@pytest.mark.parametrize(
    "args, needle",
    [
        (("reduce", "--order", "9"), "--order must be a whole number in [1, 7], got 9"),
        (
            ("reduce", "--order", "0", "--method", "modal"),
            "--order must be a whole number in [1, 7], got 0",
        ),
        (
            ("reduce", "--order", "4", "--method", "hankel"),
            "--method must be one of 'balanced', 'modal', 'singular-perturbation', got 'hankel'",
        ),
        (
            ("reduce", "--order", "3", "--method", "singular-perturbation"),
            "--order: order must be one of 8, 6, 4, 2",
        ),
        (("reduce", "--order", "8", "--method", "singular-perturbation"), "is the full model"),
        (("reduce", "--order", "4", "--case", "pump"), "--case must be one of"),
        (
            ("reduce", "--order", "2", "--method", "modal", "--scenarios", "nosuch"),
            "--scenarios applies to --method singular-perturbation only",
        ),
        (("reduce", "--order", "4", "--params", "nosuchset"), "nosuchset"),
        (("reduce", "--order", "4", "--plot", "x.txt"), "--plot"),
        (("routh", "--symbols", "bogus"), "--symbols: unknown parameter 'bogus'"),
        (("routh", "--symbols", "K_AG", "--order", "5"), "--order: order must be one of"),
        (("routh", "--symbols", "K_AG,K_SV,k_1,d"), "--symbols: give 1 to 3"),
        (
            ("routh", "--symbols", "K_AG", "--grid", "1"),
            "--grid must be a whole number in [2, 60], got 1",
        ),
        (("routh", "--symbols", "K_AG", "--range", "K_SV=1:2"), "--range K_SV: not one of"),
        (("routh", "--symbols", "K_AG", "--range", "K_AG=1"), "expected KEY=START:STOP"),
        (("routh", "--symbols", "K_AG", "--range", "K_AG=-5:5"), "--range K_AG=-5: parameter K_AG"),
        (("routh", "--symbols", "K_AG", "--range", "K_AG=0:1e30"), "outside the physical range"),
        (
            ("routh", "--symbols", "K_AG", "--range", "K_AG=1:2", "--range", "K_AG=3:4"),
            "each key once",
        ),
        (("rlocus", "--vary", "d=1:2"), "expected KEY=START:STOP:N"),
        (("rlocus", "--vary", "d=5mm:9mm:1"), "N must be in 2..2000"),
        (("rlocus", "--vary", "d=5mm:9mm:x"), "N must be a whole number"),
        (("rlocus", "--vary", "bogus=1:2:3"), "unknown parameter 'bogus'"),
        (("rlocus", "--vary", "d=5mm:5mm:3"), "START equals STOP"),
        (("rlocus", "--vary", "d=-1mm:5mm:3"), "d = -0.001 is invalid"),
        (("rlocus", "--vary", "d=5mm:9mm:3", "--vary", "d=1mm:2mm:3"), "each key once"),
        (("phase-plane", "--grid", "3"), "--grid must be a whole number in [5, 81], got 3"),
        (("phase-plane", "--t-full", "0"), "--t-full must be a number in (0, 20] s, got 0"),
    ],
)
def test_bad_input_is_one_line_exit_2(cli, cli_error, tmp_path, args, needle):
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    cli_error(cli(*args), needle, tmp_path, before)
