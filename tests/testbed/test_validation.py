"""Validation layer: data loading and checks, Eq. 25 RMSE per 2001-point set, I/D split, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lspump.cli import app
from lspump.errors import LspumpError
from lspump.model.sets import load
from lspump.testbed import data, metrics, profiles, simulation, synthetic

SHIPPED = synthetic.synthetic_path()


def test_rmse_hand_computed():
    # errors 1, -1, 2, 0 -> sqrt((1 + 1 + 4 + 0) / 4) = sqrt(1.5)
    assert metrics.rmse([1, 2, 3, 4], [0, 3, 1, 4]) == pytest.approx(np.sqrt(1.5), rel=1e-15)


def test_sets_of_2001_points_and_phases():
    n = 60001  # 60 s at 1 kHz
    b = metrics.segment_bounds(n)
    assert len(b) == 30 and all(hi - lo == 2001 for lo, hi in b)
    assert b[1][0] == 2000 and b[-1][1] == n  # neighbours share the boundary sample
    ph = metrics.phases(len(b))
    assert ph[:15] == ["I"] * 15 and ph[15:] == ["D"] * 15
    # per-set RMSE on a tiny case: sets of 3 points over 7 samples -> 3 sets
    w = np.array([0, 0, 0, 0, 0, 0, 0.0])
    w_hat = np.array([3, 0, 0, 0, 3, 3, 3.0])
    r = metrics.set_rmse(w, w_hat, set_points=3)  # sets [0:3], [2:5], [4:7]
    np.testing.assert_allclose(r, [np.sqrt(3), np.sqrt(3), 3.0])
    s = metrics.summarize(r, metrics.phases(3))  # odd: middle set counts as I
    assert s["I"] == {"mean": pytest.approx(np.sqrt(3)), "max": pytest.approx(np.sqrt(3)),
                      "min": pytest.approx(np.sqrt(3))}
    assert s["D"]["mean"] == 3.0


def _write(tmp_path, text, name="run.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = "time [s],load_pressure [bar],discharge_pressure [MPa],flow [L/min]\n" + "".join(
    f"{i / 1000},{20 + i},{5.0 + i / 10},{20}\n" for i in range(5))


def test_units_converted_and_sidecar(tmp_path):
    p = _write(tmp_path, GOOD)
    (tmp_path / "run.toml").write_text('speed = "750 rpm"\nfcv_area = "6.5 mm^2"\n')
    d = data.load_test_data(p)
    assert d.load_pressure[1] == pytest.approx(21e5)
    assert d.discharge_pressure[1] == pytest.approx(5.1e6)
    assert d.flow[0] == pytest.approx(20e-3 / 60)
    assert d.speed == pytest.approx(750 * 2 * np.pi / 60)
    assert d.fcv_area == pytest.approx(6.5e-6)
    assert data.load_test_data(p, speed="500").speed == pytest.approx(500 * 2 * np.pi / 60)


@pytest.mark.parametrize("text,needle", [
    (GOOD.replace("load_pressure", "load_presure"), "did you mean 'load_presure [bar]'"),
    (GOOD.replace("discharge_pressure [MPa]", "pd [MPa]"), "missing column 'discharge_pressure'"),
    (GOOD.replace("0.002,", "0.001,"), "duplicated time"),
    (GOOD.replace("0.003,", "0.0005,"), "not strictly increasing"),
    (GOOD.replace(",22,", ",,"), "missing/NaN"),
    (GOOD.replace(",23,", ",-3,"), "below -1 bar"),
    (GOOD.replace("[bar]", "[furlong]"), "unknown unit 'furlong'"),
    (GOOD.replace("[bar]", "[L/min]"), "is a m^3/s unit"),
])
def test_bad_inputs_name_the_problem(tmp_path, text, needle):
    p = _write(tmp_path, text)
    with pytest.raises(LspumpError) as e:
        data.load_test_data(p)
    assert needle in str(e.value) and "run.csv" in str(e.value)


def test_bad_sidecar_and_missing_file(tmp_path):
    p = _write(tmp_path, GOOD)
    (tmp_path / "run.toml").write_text('speed = "500 bar"\n')
    with pytest.raises(LspumpError, match="speed"):
        data.load_test_data(p)
    with pytest.raises(LspumpError, match="not found"):
        data.load_test_data(tmp_path / "nope.parquet")


def test_csv_and_parquet_round_trip(tmp_path):
    d = data.load_test_data(SHIPPED).slice(0, 1.0)
    for suffix in (".csv", ".parquet"):
        out = data.save_test_data(d, tmp_path / f"rt{suffix}")
        back = data.load_test_data(out)
        np.testing.assert_allclose(back.t, d.t, rtol=1e-9)
        np.testing.assert_allclose(back.discharge_pressure, d.discharge_pressure, rtol=1e-9)
        np.testing.assert_allclose(back.flow, d.flow, rtol=1e-9)
        assert back.speed == pytest.approx(d.speed) and back.fcv_area == pytest.approx(d.fcv_area)


def test_shipped_file_is_synthetic_and_reproducible():
    d = data.load_test_data(SHIPPED)
    assert d.meta["synthetic"] is True and "synthetic" in SHIPPED.name
    assert d.n == 60001 and d.meta["true"]["beta"] == 2.0e9
    # the droop of the "true" variant is an ordinary parameter key of the model
    assert d.meta["true"]["ls_droop"] == 0.07 and d.meta["true"]["ls_droop_knee"] == 13e6
    assert not any(k.startswith("droop") for k in d.meta["true"])
    assert "SYNTHETIC" in d.meta["description"]
    assert SHIPPED.stat().st_size < 2e6
    regen = synthetic.make_synthetic(duration=60)  # same defaults, same seed
    # the file stores 4 significant digits: a regeneration may flip the last stored digit of a
    # value that lies on a rounding boundary (integrator round-off), never more
    for a, b in ((regen.discharge_pressure, d.discharge_pressure),
                 (regen.load_pressure, d.load_pressure)):
        ulp = 10.0 ** (np.floor(np.log10(np.abs(b))) - 3)
        assert np.all(np.abs(a - b) <= ulp * 1.0001)
        assert np.mean(np.abs(a - b) > 0.5 * ulp) < 1e-3  # flipped digits are rare
    np.testing.assert_allclose(regen.flow, d.flow, rtol=1e-9)


def test_fcv_area_for_flow():
    p = load("table2")
    a = profiles.fcv_area_for_flow(p, "20 L/min")
    assert a == pytest.approx(20e-3 / 60 / (0.62 * np.sqrt(2 * 2.9e6 / 850)))
    with pytest.raises(LspumpError):
        profiles.fcv_area_for_flow(p, "20 bar")


def test_validate_true_params_hit_noise_floor():
    """With the true parameters the RMSE of each set is the 45 kPa measurement noise (plus the
    input-filter error); with table2 (beta 2.8 GPa, no droop) the high-pressure sets are worse."""
    d = data.load_test_data(SHIPPED).slice(20.0, 36.0)  # 8 sets across the top of the profile
    true = metrics.validate(synthetic.synthetic_true_params(), d)
    assert true.rmse_sets.size == 8
    assert np.all((true.rmse_sets > 40e3) & (true.rmse_sets < 55e3)), true.rmse_sets
    t2 = metrics.validate(load("table2"), d)
    assert t2.rmse_summary()["I"]["max"] > 150e3  # the Ch. 4.1 offset above 13 MPa
    js = json.loads(t2.to_json())
    assert [s["phase"] for s in js["sets"]] == ["I"] * 4 + ["D"] * 4
    assert js["summary"]["D"]["max"] == pytest.approx(max(t2.rmse_sets[4:]))
    f, ad, am = t2.fft(3)
    assert f.size == ad.size == am.size == 1001
    assert len(t2.to_frame()) == 8


def test_cli_validate_json_and_report(tmp_path):
    d = data.load_test_data(SHIPPED).slice(0, 8.0)
    path = data.save_test_data(d, tmp_path / "short.parquet")
    r = CliRunner().invoke(app, ["validate", str(path), "--params", "table2", "--json",
                                 "--speed", "500rpm", "--report", str(tmp_path / "r.html")])
    assert r.exit_code == 0, r.output
    js = json.loads(r.stdout)
    assert len(js["sets"]) == 4 and set(js["summary"]) == {"I", "D"}
    html = (tmp_path / "r.html").read_text()
    assert "data:image/png;base64," in html and "<img src=\"http" not in html
    bad = CliRunner().invoke(app, ["validate", str(path), "--params", "table2",
                                   "--set", "bta=2GPa"])
    assert bad.exit_code == 2 and "error: unknown parameter 'bta'" in bad.output


def test_simulate_test_uses_simulate_and_model_droop():
    """simulate_test runs lspump.simulate.simulate on the data grid (progress passed through);
    the margin droop comes from the model's ls_droop: table2 at ~20 MPa load regulates about
    3.09 MPa without droop and about 2.60 MPa with ls_droop = 0.07 (Ch. 4.1's 2.6 MPa)."""
    d = data.load_test_data(SHIPPED).slice(28.0, 30.0)  # the 20 MPa plateau
    fracs = []
    p = load("table2")
    s0 = simulation.simulate_test(p, d, chunks=4, progress=fracs.append)
    assert fracs == pytest.approx([0.25, 0.5, 0.75, 1.0])
    assert s0.t.size == d.n and s0.info["steps"] > 0 and s0.info["rtol"] == 1e-4
    s1 = simulation.simulate_test(p.replace(ls_droop=0.07), d)
    m0, m1 = s0.margin[1000:].mean(), s1.margin[1000:].mean()
    assert m0 == pytest.approx(3.09e6, abs=0.03e6)
    assert m1 == pytest.approx(2.60e6, abs=0.03e6)
    with pytest.raises(LspumpError, match="Nyquist"):
        simulation.simulate_test(p, d, input_filter_hz=600.0)


def test_zero_phase_lowpass_matches_scipy_and_closed_form():
    """The NumPy zero-phase Butterworth equals scipy's sosfiltfilt away from the edges, and
    has the closed-form gain |H|² = 1/2 at the cut-off and the DC gain 1."""
    from scipy.signal import butter, sosfiltfilt

    from lspump.signals import zero_phase_lowpass

    rate, fc = 1000.0, 30.0
    rng = np.random.default_rng(7)
    y = np.cumsum(rng.normal(size=6000)) + rng.normal(size=6000)
    a = sosfiltfilt(butter(4, fc / (rate / 2), output="sos"), y)
    b = zero_phase_lowpass(y, fc, rate)
    edge = int(12 * rate / fc)
    assert np.abs(a - b)[edge:-edge].max() < 1e-9 * np.ptp(y)
    t = np.arange(20000) / rate
    s = zero_phase_lowpass(3.0 + np.sin(2 * np.pi * fc * t), fc, rate)
    mid = slice(5000, 15000)
    assert (s[mid].max() - s[mid].min()) / 2 == pytest.approx(0.5, rel=1e-3)
    assert s[mid].mean() == pytest.approx(3.0, abs=1e-6)
