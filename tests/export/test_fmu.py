"""FMU export (FMI 2.0 and 3.0 model exchange), checked with fmpy: the FMU validates, an fmpy
simulation of ``thesis`` over 2 s matches ``lspump simulate`` to 1e-4 of each state's range,
scenario 2's limit cycle has the same dominant frequency, the directional derivatives are the
exact Jacobian, parameters are tunable, inputs drive the model, FMU states round-trip, and the
binary is self-contained (libc and libm only)."""

from __future__ import annotations

import json
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

import lspump
from lspump.errors import LspumpError
from lspump.export import fmu as F
from lspump.model import equations as model
from lspump.model.inputs import Inputs
from lspump.signals import metrics

pytestmark = pytest.mark.skipif(F.compiler() is None, reason="no C compiler")
STATES = [f"x{i}" for i in range(1, 9)]
TIGHT = lspump.Solver(rtol=1e-10, atol=1e-10)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmus")
    out = {}
    for key, name, kw in (
        ("thesis-2", "thesis", {}),
        ("thesis-3", "thesis", {"fmi_version": "3.0"}),
        ("s2", "thesis-scenario2", {}),
        ("table2", "table2", {}),
        ("eq", "thesis", {"start": "equilibrium"}),
    ):
        out[key] = F.build_fmu(lspump.load_set(name), d / f"{key.replace('-', '_')}.fmu", **kw)
    return out


def _sim(path, names, t_end, **kw):
    kw.setdefault("relative_tolerance", 1e-8)
    kw.setdefault("output_interval", 1e-4)
    return simulate_fmu(str(path), stop_time=t_end, output=names, **kw)


@pytest.mark.parametrize("key", ["thesis-2", "thesis-3", "s2", "table2", "eq"])
def test_fmu_validates_and_is_self_contained(fmus, key):
    res = fmus[key]
    assert validate_fmu(str(res.path)) == []
    md = read_model_description(str(res.path))
    assert md.fmiVersion == res.fmi_version
    assert md.modelExchange is not None and md.coSimulation is None
    with zipfile.ZipFile(res.path) as z:
        xml = z.read("modelDescription.xml").decode()
    # fmpy reads the FMI 2 attribute only; FMI 3 spells it with a plural
    attr = "providesDirectionalDerivative" + ("" if res.fmi_version == "2.0" else "s")
    assert f'{attr}="true"' in xml
    n = 8 if res.load_model == "motor" else 6
    assert md.numberOfContinuousStates == n
    names = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "input"] == (
        ["A_o", "omega_p"] if n == 8 else ["A_o", "omega_p", "p_load"]
    )
    for out in ["swash_angle", "margin_pressure", *model.state_names(res.load_model)]:
        assert names[out].causality == "output"
    for k in ("K_AG", "K_SV", "beta", "x_null"):
        assert names[k].causality == "parameter" and names[k].variability == "tunable"
    with zipfile.ZipFile(res.path) as z:
        files = set(z.namelist())
        lib = next(f for f in files if f.startswith("binaries/"))
        assert f"sources/{res.model_identifier}.c" in files
        data = z.read(lib)
    # self-contained: no Python, CasADi or SUNDIALS inside; only libc/libm needed
    lib_path = res.path.with_suffix(".so")
    lib_path.write_bytes(data)
    if shutil.which("readelf"):
        dyn = subprocess.run(
            ["readelf", "-d", str(lib_path)], capture_output=True, text=True
        ).stdout
        needed = sorted(
            line.split("[")[1].rstrip("]") for line in dyn.splitlines() if "(NEEDED)" in line
        )
        assert set(needed) <= {"libm.so.6", "libc.so.6"}, needed
        syms = subprocess.run(
            ["readelf", "--dyn-syms", "-W", str(lib_path)], capture_output=True, text=True
        ).stdout
        exported = {
            ln.split()[-1]
            for ln in syms.splitlines()
            if " GLOBAL " in ln and " UND " not in ln and "FUNC" in ln
        }
        assert exported and all(s.startswith("fmi") for s in exported), exported
    for blob in (b"Py_Initialize", b"CVodeCreate", b"casadi_Function"):
        assert blob not in data


def _compare(res_fmu, sim, names):
    """max |x_fmu - x_lspump| / range(x_lspump) per state, on lspump's grid."""
    out = {}
    for i, n in enumerate(names):
        a = np.interp(sim.t, res_fmu["time"], res_fmu[n])
        out[n] = float(np.max(np.abs(a - sim.x[:, i])) / np.ptp(sim.x[:, i]))
    return out


@pytest.mark.parametrize("key", ["thesis-2", "thesis-3"])
def test_thesis_2s_matches_lspump_simulate(fmus, key):
    r = _sim(fmus[key].path, STATES + ["swash_angle", "margin_pressure"], 2.0)
    sim = lspump.simulate(lspump.load_set("thesis"), t_end=2.0, solver=TIGHT)
    diff = _compare(r, sim, STATES)
    print(
        f"FMI {fmus[key].fmi_version} vs lspump simulate, max |diff| / range: "
        + ", ".join(f"{k} {v:.2e}" for k, v in diff.items())
    )
    assert max(diff.values()) < 1e-4, diff
    sw = np.interp(sim.t, r["time"], r["swash_angle"])
    assert np.max(np.abs(sw - sim.signal("swash_angle"))) < 1e-4 * np.ptp(sim.signal("swash_angle"))
    mp = np.interp(sim.t, r["time"], r["margin_pressure"])
    assert np.max(np.abs(mp - sim.signal("margin_pressure"))) < 1e-4 * np.ptp(
        sim.signal("margin_pressure")
    )


def test_scenario2_dominant_frequency(fmus):
    """Same limit cycle (47.5 Hz), both on a 1 ms grid over the second half of 4 s."""
    T = 4.0
    r = _sim(fmus["s2"].path, ["x1", "x4", "x6"], T, relative_tolerance=1e-6, output_interval=1e-3)
    sim = lspump.simulate(lspump.load_set("thesis-scenario2"), t_end=T)
    w = r["time"] >= T / 2 - 1e-9
    for n in ("x1", "x4", "x6"):
        f_fmu = metrics(r["time"][w], r[n][w])["dominant_frequency_hz"]
        f_ls = sim.metrics([n])[n]["dominant_frequency_hz"]
        print(f"scenario 2 {n}: fmpy {f_fmu:.4f} Hz, lspump {f_ls:.4f} Hz")
        assert f_fmu == pytest.approx(f_ls, abs=0.02)
        assert f_fmu == pytest.approx(47.51, abs=0.05)


def _instance(res, name="t"):
    md = read_model_description(str(res.path))
    unzip = extract(str(res.path))
    if res.fmi_version == "2.0":
        from fmpy.fmi2 import FMU2Model

        m = FMU2Model(
            guid=md.guid,
            unzipDirectory=unzip,
            modelIdentifier=md.modelExchange.modelIdentifier,
            instanceName=name,
        )
        m.instantiate()
        m.setupExperiment(startTime=0.0)
        m.enterInitializationMode()
        m.exitInitializationMode()
    else:
        from fmpy.fmi3 import FMU3Model

        m = FMU3Model(
            guid=md.guid,
            unzipDirectory=unzip,
            modelIdentifier=md.modelExchange.modelIdentifier,
            instanceName=name,
        )
        m.instantiate()
        m.enterInitializationMode(startTime=0.0)
        m.exitInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return m, vr, md


@pytest.mark.parametrize("key", ["thesis-2", "thesis-3"])
def test_directional_derivatives_are_the_exact_jacobian(fmus, key):
    res = fmus[key]
    p = lspump.load("thesis")
    op = lspump.trim(p)
    m, vr, _ = _instance(res)
    get = m.getReal if res.fmi_version == "2.0" else m.getFloat64
    set_ = m.setReal if res.fmi_version == "2.0" else m.setFloat64
    set_([vr[n] for n in STATES], list(op.state))
    J = model.jacobian(p, op.state)
    Bu = model.input_jacobian(p, op.state)
    ders = [vr[f"der({n})"] for n in STATES]
    for j, n in enumerate(STATES + ["A_o", "omega_p"]):
        col = np.array(m.getDirectionalDerivative(ders, [vr[n]], [1.0]))
        ref = J[:, j] if j < 8 else Bu[:, j - 8]
        np.testing.assert_allclose(col, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    # an output: d swash_angle / d x6 is the linearization's C entry (Eq. 7)
    lin = lspump.linearize(p, op)
    d = m.getDirectionalDerivative([vr["swash_angle"]], [vr["x6"]], [1.0])[0]
    assert d == pytest.approx(lin.C[8, 5], rel=1e-12)
    # a state as an output: the identity; derivatives match GetReal of der(x)
    assert m.getDirectionalDerivative([vr["x1"]], [vr["x1"], vr["x2"]], [2.0, 5.0])[0] == 2.0
    np.testing.assert_allclose(get(ders), model.rhs(p, op.state), rtol=1e-12, atol=1e-6)
    m.terminate()
    m.freeInstance()


def test_fmu_state_round_trip(fmus):
    res = fmus["thesis-2"]
    m, vr, _ = _instance(res)
    x = [float(v) for v in lspump.trim(lspump.load("thesis")).state]
    m.setReal([vr[n] for n in STATES], x)
    s = m.getFMUstate()
    blob = m.serializeFMUstate(s)
    m.setReal([vr["x1"]], [1.0])
    m.setFMUstate(m.deSerializeFMUstate(blob))
    assert m.getReal([vr["x1"]])[0] == x[0]
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):
        m.deSerializeFMUstate(blob[:-1])
    m.freeFMUstate(s)
    m.terminate()
    m.freeInstance()


def test_tunable_parameter_changes_the_model(fmus):
    """K_AG = 30 N s/m in the scenario-2 FMU (a start value) equals lspump's scenario 2 with
    --set K_AG=30: the limit cycle is gone."""
    p30 = lspump.load("thesis-scenario2", {"K_AG": 30})
    c0, c30 = model.constants(lspump.load("thesis-scenario2")), model.constants(p30)
    changed = [n for n, a, b in zip(model.CONSTANT_NAMES, c0, c30) if a != b]
    assert changed == ["K_AG"]
    r = _sim(fmus["s2"].path, STATES, 2.0, start_values={"K_AG": 30.0})
    sim = lspump.simulate(p30, t_end=2.0, solver=TIGHT)
    diff = _compare(r, sim, STATES)
    assert max(diff.values()) < 1e-4, diff
    assert np.ptp(sim.x[sim.t > 1.5, 0]) < 1e4  # settling (the cycle's x1 swing: 3.4e5 Pa)


@pytest.mark.parametrize("key", ["thesis-2", "thesis-3", "table2"])
def test_inputs_reach_the_model(fmus, key):
    """Set inputs and states through the FMI API: the derivatives are the model's f(x, u)."""
    res = fmus[key]
    p = lspump.load("table2" if key == "table2" else "thesis")
    m, vr, _ = _instance(res)
    get = m.getReal if res.fmi_version == "2.0" else m.getFloat64
    set_ = m.setReal if res.fmi_version == "2.0" else m.setFloat64
    names = list(model.state_names(p))
    x = np.asarray(lspump.trim(p).state) * 1.01
    u = np.array([1.3 * p.A_o, 0.9 * p.omega_p, 4e6 if key == "table2" else 0.0])
    set_([vr[n] for n in names], list(x))
    ins = ["A_o", "omega_p"] + (["p_load"] if key == "table2" else [])
    set_([vr[n] for n in ins], list(u[: len(ins)]))
    np.testing.assert_allclose(
        get([vr[f"der({n})"] for n in names]), model.rhs(p, x, u), rtol=1e-12, atol=1e-9
    )
    outs = model.outputs_numpy(x[None], u[None], model.constants(p), p.load_model)
    np.testing.assert_allclose(
        get([vr["swash_angle"], vr["fcv_flow"]]),
        [outs["swash_angle"][0], outs["fcv_flow"][0]],
        rtol=1e-12,
    )
    m.terminate()
    m.freeInstance()


def test_constant_inputs_in_a_simulation(fmus):
    """The test bed from rest at 8 MPa load and a larger FCV area (start values of the inputs)
    equals lspump's run with the same inputs."""
    t2 = lspump.load("table2")
    names = list(model.state_names(t2))
    r = _sim(fmus["table2"].path, names, 1.0, start_values={"p_load": 8e6, "A_o": 1.2 * t2.A_o})
    sim = lspump.simulate(
        t2, t_end=1.0, solver=TIGHT, inputs=Inputs.from_params(t2, p_load=8e6, A_o=1.2 * t2.A_o)
    )
    diff = _compare(r, sim, names)
    assert max(diff.values()) < 1e-4, diff


def test_ramp_input_through_fmpy(fmus):
    """An FCV-area ramp given to fmpy as an input table. fmpy holds a continuous input
    between its communication points (here every 0.1 ms), lspump interpolates it linearly:
    the runs agree to 1e-3 of each state's range."""
    p = lspump.load("thesis")
    tt = np.array([0.0, 0.5, 1.0, 2.0])
    a = np.array([p.A_o, p.A_o, 1.2 * p.A_o, 1.2 * p.A_o])
    sig = np.array(list(zip(tt, a)), dtype=[("time", float), ("A_o", float)])
    r = _sim(fmus["thesis-2"].path, STATES, 2.0, input=sig)
    sim = lspump.simulate(p, t_end=2.0, solver=TIGHT, inputs=Inputs.from_params(p, A_o=(tt, a)))
    diff = _compare(r, sim, STATES)
    print(
        "A_o ramp, fmpy vs lspump, max |diff| / range: "
        + ", ".join(f"{k} {v:.1e}" for k, v in diff.items())
    )
    assert max(diff.values()) < 1e-3, diff
    base = lspump.simulate(p, t_end=2.0, solver=TIGHT)
    assert r["x8"][-1] > 1.15 * base.x[-1, 7]  # the opened FCV drives the motor faster


def test_equilibrium_start(fmus):
    res = fmus["eq"]
    m, vr, md = _instance(res)
    d = np.array(m.getReal([vr[f"der({n})"] for n in STATES]))
    assert np.all(np.abs(d / model.state_scale("motor")) < 1e-6)
    m.terminate()
    m.freeInstance()
    r = _sim(res.path, ["x1"], 0.5, relative_tolerance=1e-8)
    op = lspump.trim(lspump.load("thesis"))
    assert np.max(np.abs(r["x1"] - op.state[0])) < 1e-6 * op.state[0]


def test_build_errors(tmp_path, monkeypatch):
    p = lspump.load_set("thesis")
    with pytest.raises(LspumpError, match="fmi_version"):
        F.build_fmu(p, tmp_path / "a.fmu", fmi_version="1.0")
    with pytest.raises(LspumpError, match="start must be"):
        F.build_fmu(p, tmp_path / "a.fmu", start="trim")
    with pytest.raises(LspumpError, match="stop_time"):
        F.build_fmu(p, tmp_path / "a.fmu", stop_time=0)
    with pytest.raises(LspumpError, match=".fmu"):
        F.build_fmu(p, tmp_path / "a.zip")
    with pytest.raises(LspumpError, match="model_identifier"):
        F.build_fmu(p, tmp_path / "a.fmu", model_identifier="1 bad")
    with pytest.raises(LspumpError, match="Parameters or a ParameterSet"):
        F.build_fmu("thesis", tmp_path / "a.fmu")
    monkeypatch.setattr(F, "compiler", lambda: None)
    with pytest.raises(LspumpError, match="needs a C compiler"):
        F.build_fmu(p, tmp_path / "a.fmu")
    monkeypatch.setattr(F, "compiler", lambda: "/bin/false")
    with pytest.raises(LspumpError, match="compiling the FMU"):
        F.build_fmu(p, tmp_path / "a.fmu")
    assert list(tmp_path.iterdir()) == []


def test_wrong_guid_is_refused(fmus):
    from fmpy.fmi2 import FMU2Model

    res = fmus["thesis-2"]
    md = read_model_description(str(res.path))
    m = FMU2Model(
        guid="{00000000-0000-0000-0000-000000000000}",
        unzipDirectory=extract(str(res.path)),
        modelIdentifier=md.modelExchange.modelIdentifier,
        instanceName="g",
    )
    with pytest.raises(Exception, match="Failed to instantiate"):  # noqa: B017 - fmpy's own
        m.instantiate()


def test_export_fmu_command(cli, tmp_path):
    r = cli(
        "export-fmu",
        "--params",
        "thesis-scenario2",
        "--set",
        "K_AG=20",
        "--out",
        "s.fmu",
        "--fmi-version",
        "3.0",
        "--json",
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["fmi_version"] == "3.0" and doc["parameters"]["K_AG"] == 20.0
    assert doc["inputs"] == ["A_o", "omega_p"] and "swash_angle" in doc["outputs"]
    assert validate_fmu(str(tmp_path / "s.fmu")) == []
    r = cli("export-fmu", "--out", "t.fmu")
    assert r.exit_code == 0 and "wrote t.fmu" in r.stdout


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--out", "x.zip"], "use a .fmu suffix"),
        (
            ["--out", "x.fmu", "--fmi-version", "1.0"],
            "--fmi-version must be one of '2.0', '3.0', got '1.0'",
        ),
        (["--out", "x.fmu", "--start", "trim"], "--start must be"),
        (["--out", "x.fmu", "--stop-time", "-1"], "--stop-time must be a number > 0 s, got -1"),
        (["--out", "x.fmu", "--params", "nope"], "nope"),
        (["--out", "x.fmu", "--set", "K_AG=-1"], "K_AG"),
        (["--out", "missing/x.fmu"], "does not exist"),
    ],
)
def test_export_fmu_command_errors(cli, cli_error, tmp_path, args, needle):
    cli_error(cli("export-fmu", *args), needle, tmp_path, [])
