"""The line components (``ls_line``, ``hose``, ``relief``; lspump.model.components.lines) checked
against closed forms (orifice divider, small-signal pole, effective bulk modulus, laminar
drop, relief characteristic), the exact CasADi Jacobian against central differences of the
float right-hand side, their power balances, bad values, and the thesis's operating point
recovered through a negligible LS line."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

import lspump
import lspump.model.components.lines  # noqa: F401  (registers ls_line, hose, relief)
from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model.components.orifices import FLOAT
from lspump.model.system import Circuit, ComponentSpec

THESIS = lspump.load("thesis")
MOTOR = ComponentSpec("motor", "motor", (("thesis", True),), (("a", "L"),), ())
TESTBED_LOAD = ComponentSpec("pressure", "load", (("thesis", True),), (("a", "L"),), ())

LS_VALUES = {
    "volume": 5e-6,
    "nozzle_diameter": 0.8e-3,
    "bleed_diameter": 0.6e-3,
    "discharge_coefficient": 0.7,
    "length": 0.0,
    "inner_diameter": 0.0,
}
HOSE_VALUES = {
    "length": 2.0,
    "inner_diameter": 12.7e-3,
    "wall_modulus": 2.5e9,
    "wall_thickness": 5e-3,
}
RELIEF_VALUES = {
    "cracking_pressure": 11e6,
    "gradient": 6e8,
    "time_constant": 2e-3,
    "smoothing": 1e5,
}


def _spec(typ, name, ports, values, **options):
    return ComponentSpec(
        typ,
        name,
        tuple(sorted(options.items())),
        tuple(sorted(ports.items())),
        tuple(values.items()),
    )


def _pump(ls="L"):
    return ComponentSpec("pump", "pump", (), (("C", "C"), ("LS", ls), ("P", "P"), ("X", "C")), ())


def _fcv(a="P"):
    return ComponentSpec("fcv", "fcv", (), (("a", a), ("b", "L")), ())


def ls_line(values=None, **options):
    return _spec(
        "ls_line", "ls_line", {"a": "L", "b": "LS"}, {**LS_VALUES, **(values or {})}, **options
    )


def hose(values=None, **options):
    return _spec(
        "hose", "hose", {"a": "P", "b": "VB"}, {**HOSE_VALUES, **(values or {})}, **options
    )


def relief(values=None, **options):
    return _spec(
        "relief", "relief", {"a": "P", "b": "T"}, {**RELIEF_VALUES, **(values or {})}, **options
    )


def params(*extra, load=MOTOR, base=THESIS):
    """The thesis's circuit (pump, fcv, motor or test-bed pressure) with ``extra`` components
    wired by the conventions of docs/components.md (an ls_line between L and LS, a hose between P and
    VB with the fcv then fed from VB)."""
    types = {c.type for c in extra}
    comps = [
        _pump("LS" if "ls_line" in types else "L"),
        _fcv("VB" if "hose" in types else "P"),
        load,
        *extra,
    ]
    return dataclasses.replace(base, circuit=Circuit(tuple(comps)))


def _op_state(p, rng=None, spread=0.0):
    """A state near the thesis's operating point, extended to the system's extra states
    (pressures near the pump or load pressure, flows near the motor's), optionally perturbed."""
    op = lspump.trim(THESIS).state
    base = dict(zip(model.state_names(THESIS), op))
    x = []
    for name in p.system.state_names:
        if name in base:
            v = base[name]
        elif name.startswith("ls_line."):
            v = base["x3"] * 0.98
        elif name.startswith("hose.p"):
            v = base["x1"] * 0.99
        elif name.startswith("hose.q") or name == "relief.q":
            v = THESIS.V_m * base["x8"]
        else:
            raise AssertionError(name)
        x.append(v)
    x = np.array(x)
    if rng is not None:
        scale = model.state_scale(p)
        x = x + spread * scale * rng.uniform(-1, 1, x.size)
    return x


def fd_jacobian(p, x, u, rel=1e-6):
    """∂f/∂x by central differences of the plain-float right-hand side (written here, no AD)."""
    c = list(model.constants(p))
    scale = model.state_scale(p)
    J = np.zeros((x.size, x.size))
    for j in range(x.size):
        e = np.zeros(x.size)
        e[j] = rel * scale[j]
        fp = np.array(model.rhs_float(x + e, list(u), c, p.model_key))
        fm = np.array(model.rhs_float(x - e, list(u), c, p.model_key))
        J[:, j] = (fp - fm) / (2 * e[j])
    return J


def _row(p, name):
    return p.system.index(name)


def _phi_slope(dp, dl):
    """d/dΔp of Δp (Δp² + Δl²)^(-1/4) (the regularised sqrt of Eq. 2, R10), by hand."""
    r = dp * dp + dl * dl
    return (0.5 * dp * dp + dl * dl) * r**-1.25


def divider(p_high, d_n, d_b, p_tank=THESIS.P_tank, dl=THESIS.dp_laminar):
    """(sharp divider, its first-order correction for the regularisation) [Pa]: q_n = q_b with
    the turbulent law gives p = (A_n² p_H + A_b² P_t)/(A_n² + A_b²). The regularised law (R10)
    passes sqrt|Δp| (1 - ε), ε = (Δp_l/Δp)²/4 to first order, so A_n² Δp_n (1 - 2ε_n) =
    A_b² Δp_b (1 - 2ε_b) moves the nozzle's drop by δ = 2 (ε_n - ε_b) Δp_n Δp_b/(Δp_n + Δp_b)."""
    an2, ab2 = d_n**4, d_b**4
    p = (an2 * p_high + ab2 * p_tank) / (an2 + ab2)
    if not d_b:
        return p, 0.0
    dn, db = p_high - p, p - p_tank
    eps_n, eps_b = dl**2 / (4 * dn**2), dl**2 / (4 * db**2)
    return p, -2 * (eps_n - eps_b) * dn * db / (dn + db)


# ---------------------------------------------------------------------- (a) closed forms
@pytest.mark.parametrize("bleed", [0.6e-3, 0.0])
def test_ls_line_steady_pressure_is_the_orifice_divider(bleed):
    p = params(ls_line({"bleed_diameter": bleed}), load=TESTBED_LOAD)
    c = list(model.constants(p))
    p_high = 20e6
    u = list(model.default_inputs(p))
    u[p.system.input_names.index("p_load")] = p_high
    x = _op_state(p).copy()
    i = _row(p, "ls_line.p")

    def rate(v):
        x[i] = v
        return model.rhs_float(x, u, c, p.model_key)[i]

    root = brentq(rate, 1e5, p_high + 1e5, xtol=1e-6, rtol=1e-15)
    sharp, shift = divider(p_high, LS_VALUES["nozzle_diameter"], bleed)
    assert root == pytest.approx(sharp, rel=1e-5 if bleed else 1e-12)
    # the regularisation's first-order shift explains the rest (second order: ε² ~ 1e-11)
    assert root - sharp == pytest.approx(shift, rel=1e-2, abs=1e-6)
    if bleed:
        assert abs(root - p_high) > 1e6  # the bleed really lowers the sensed pressure


@pytest.mark.parametrize(
    "values",
    [{"bleed_diameter": 0.0}, {"bleed_diameter": 0.5e-3, "length": 3.0, "inner_diameter": 4e-3}],
)
def test_ls_line_pole_is_minus_conductance_over_capacitance(values):
    """With the load pressure an input (test bed), the line's row of the Jacobian has only its
    diagonal: that entry is an eigenvalue, -(β/V)(∂q_n/∂p + ∂q_b/∂p) by hand; without bleed at
    p = p_a the nozzle is in its laminar band: ∂q_n/∂p = C_d A_n sqrt(2/ρ)/sqrt(Δp_l)."""
    p = params(ls_line(values), load=TESTBED_LOAD)
    v = {**LS_VALUES, **values}
    p_high = 15e6
    u = model.default_inputs(p)
    u[p.system.input_names.index("p_load")] = p_high
    x = _op_state(p)
    i = _row(p, "ls_line.p")
    x[i] = p_high if not v["bleed_diameter"] else 0.8 * p_high
    volume = v["volume"] + math.pi / 4 * v["inner_diameter"] ** 2 * v["length"]
    cd, s2r, dl = v["discharge_coefficient"], math.sqrt(2 / THESIS.rho), THESIS.dp_laminar
    a_n = math.pi / 4 * v["nozzle_diameter"] ** 2
    a_b = math.pi / 4 * v["bleed_diameter"] ** 2
    g = cd * a_n * s2r * _phi_slope(p_high - x[i], dl) + cd * a_b * s2r * _phi_slope(
        x[i] - THESIS.P_tank, dl
    )
    if not v["bleed_diameter"]:
        assert g == pytest.approx(cd * a_n * s2r / math.sqrt(dl), rel=1e-14)
    pole = -THESIS.beta / volume * g
    J = model.jacobian(p, x, u)
    off = np.delete(J[i], i)
    assert np.all(off == 0.0)
    assert J[i, i] == pytest.approx(pole, rel=1e-12)
    eig = np.linalg.eigvals(J)
    assert np.min(np.abs(eig - pole)) <= 1e-9 * abs(pole)


def test_ls_line_segments_laminar_drop_of_the_bleed_flow():
    """N = 3 segments: at the line's own steady state (load pressure held) the drop from the
    first to the last segment is 2 R q_b, R = 128 μ (L/3)/(π d⁴), q_b the turbulent bleed flow."""
    vals = {"length": 4.0, "inner_diameter": 2e-3, "bleed_diameter": 1.0e-3}
    p = params(ls_line(vals, segments=3), load=TESTBED_LOAD)
    v = {**LS_VALUES, **vals}
    c = list(model.constants(p))
    u = list(model.default_inputs(p))
    p_high = 20e6
    u[p.system.input_names.index("p_load")] = p_high
    x = _op_state(p)
    rows = [_row(p, f"ls_line.p{k}") for k in (1, 2, 3)]

    def res(z):
        x[rows] = z * 1e6
        return np.array(model.rhs_float(x, u, c, p.model_key))[rows] / 1e9

    z = fsolve(res, np.full(3, 15.0), xtol=1e-12)
    p1, p2, p3 = z * 1e6
    assert np.max(np.abs(res(z))) < 1e-9
    mu = THESIS.rho * THESIS.nu
    r_seg = 128 * mu * (v["length"] / 3) / (math.pi * v["inner_diameter"] ** 4)
    a_b = math.pi / 4 * v["bleed_diameter"] ** 2
    q_b = v["discharge_coefficient"] * a_b * math.sqrt(2 / THESIS.rho * (p3 - THESIS.P_tank))
    assert p1 - p3 == pytest.approx(2 * r_seg * q_b, rel=1e-5)
    assert p1 - p2 == pytest.approx(p2 - p3, rel=1e-9)
    assert p1 - p3 > 1e4  # the drop is not negligible at this diameter


def test_hose_effective_bulk_modulus_resistance_and_inertance_entries():
    """Jacobian entries of segment 1 (inertance and resistance on) against the closed forms:
    ∂ṗ1/∂q1 = β_e/V, 1/β_e = 1/β + D/(E t); ∂q̇1/∂x1 = 1/I, I = ρ (L/N)/A; ∂q̇1/∂q1 = -R/I."""
    n = 2
    p = params(hose(segments=n, inertance=True))
    x = _op_state(p)
    J = model.jacobian(p, x)
    d, length = HOSE_VALUES["inner_diameter"], HOSE_VALUES["length"]
    area = math.pi / 4 * d * d
    beta_e = 1 / (
        1 / THESIS.beta + d / (HOSE_VALUES["wall_modulus"] * HOSE_VALUES["wall_thickness"])
    )
    assert beta_e < THESIS.beta / 1.3  # the wall matters at these values
    vol = area * length / n
    inert = THESIS.rho * (length / n) / area
    res = 128 * THESIS.rho * THESIS.nu * (length / n) / (math.pi * d**4)
    ip1, iq1, iq2 = _row(p, "hose.p1"), _row(p, "hose.q1"), _row(p, "hose.q2")
    assert J[ip1, iq1] == pytest.approx(beta_e / vol, rel=1e-12)
    assert J[ip1, iq2] == pytest.approx(-beta_e / vol, rel=1e-12)
    assert J[iq1, _row(p, "x1")] == pytest.approx(1 / inert, rel=1e-12)
    assert J[iq1, iq1] == pytest.approx(-res / inert, rel=1e-12)


def test_hose_static_drop_is_r_times_flow_through_n_segments():
    """Simulated to rest, the pump-to-valve-block drop equals 128 μ L q/(π D⁴) with q the
    motor's flow (all flow passes the hose at steady state)."""
    p = params(hose(segments=3))
    r = lspump.simulate(p, t_end=10.0)
    xf = r.final_state
    q = THESIS.V_m * xf["x8"]
    d = HOSE_VALUES["inner_diameter"]
    r_total = 128 * THESIS.rho * THESIS.nu * HOSE_VALUES["length"] / (math.pi * d**4)
    assert abs(xf["x7"]) < 1e-6 and abs(xf["x5"]) < 1e-6  # at rest
    assert xf["x1"] - xf["hose.p3"] == pytest.approx(r_total * q, rel=1e-4)
    assert xf["x1"] - xf["hose.p1"] == pytest.approx(r_total * q / 3, rel=1e-4)


def _outputs(p, x, u=None):
    u = model.default_inputs(p) if u is None else u
    return p.system.equations(list(x), list(u), list(model.constants(p)), FLOAT)[1]


def test_relief_flow_at_two_pressures_and_the_smoothed_corner():
    p = params(relief())
    x = _op_state(p)
    i1 = _row(p, "x1")
    pcr, grad, w = (RELIEF_VALUES[k] for k in ("cracking_pressure", "gradient", "smoothing"))
    for above in (2e6, 10e6):  # ramp: (p - p_cr)/G
        x[i1] = pcr + above
        assert _outputs(p, x)["relief.q"] == pytest.approx(above / grad, rel=1e-14)
    x[i1] = pcr - 2 * w  # closed
    assert _outputs(p, x)["relief.q"] == 0.0
    x[i1] = pcr  # the corner: (x + w)^2/(4 w) at x = 0 is w/4
    assert _outputs(p, x)["relief.q"] == pytest.approx(w / 4 / grad, rel=1e-14)


def test_relief_with_lag_settles_on_the_static_flow_and_balances_the_pump():
    """Cracking below the thesis's 12.3 MPa: the LS pump strokes up to feed the motor and the
    relief; at rest relief.q = (x1 - p_cr)/G and pump flow = motor flow + relief flow."""
    p = params(relief(lag=True))
    r = lspump.simulate(p, t_end=10.0)
    xf = np.array(list(r.final_state.values()))
    out = _outputs(p, xf)
    x = r.final_state
    q_relief = (x["x1"] - RELIEF_VALUES["cracking_pressure"]) / RELIEF_VALUES["gradient"]
    assert q_relief > 1e-5
    assert x["relief.q"] == pytest.approx(q_relief, rel=1e-5)
    assert out["pump_flow"] == pytest.approx(THESIS.V_m * x["x8"] + q_relief, rel=1e-5)


# ---------------------------------------------------------------------- (b) exact Jacobian
CASES = {
    "ls_line": lambda: params(ls_line()),
    "ls_line_no_bleed": lambda: params(ls_line({"bleed_diameter": 0.0})),
    "ls_line_3_segments": lambda: params(
        ls_line({"length": 3.0, "inner_diameter": 4e-3}, segments=3)
    ),
    "hose_r": lambda: params(hose(segments=2)),
    "hose_r_i": lambda: params(hose(segments=3, inertance=True)),
    "hose_i": lambda: params(hose(inertance=True, resistance=False)),
    "relief": lambda: params(relief()),
    "relief_lag": lambda: params(relief(lag=True)),
    "all": lambda: params(hose(segments=2, inertance=True), relief(lag=True), ls_line()),
}


def _relief_regions(p, x, k):
    """Put x1 in a chosen region of the relief's characteristic (point k: below, in the
    corner, above), far from the two kinks at p_cr ± w relative to the difference step."""
    if "relief" not in p.circuit.names():
        return x
    pcr, w = RELIEF_VALUES["cracking_pressure"], RELIEF_VALUES["smoothing"]
    x[_row(p, "x1")] = pcr + (-3 * w, 0.3 * w, 8 * w)[k % 3]
    return x


@pytest.mark.parametrize("case", sorted(CASES))
def test_exact_jacobian_matches_central_differences(case):
    p = CASES[case]()
    rng = np.random.default_rng(17)
    scale = model.state_scale(p)
    u = model.default_inputs(p)
    for k in range(3):
        x = _relief_regions(p, _op_state(p, rng, spread=0.05), k)
        J = model.jacobian(p, x, u)
        Jfd = fd_jacobian(p, x, u)
        # compare on the scaled states (rows and columns in their own magnitudes)
        S, Sfd = J * scale / scale[:, None], Jfd * scale / scale[:, None]
        tol = 1e-6 * np.max(np.abs(S), axis=1, keepdims=True)
        assert np.all(np.abs(S - Sfd) <= tol + 1e-6 * np.abs(S)), (case, k)
        mine = [i for i, n in enumerate(p.system.state_names) if "." in n]
        assert not mine or np.any(S[mine] != 0.0)


# ---------------------------------------------------------------------- (c) power balance
@pytest.mark.parametrize("case", sorted(CASES))
def test_power_balance_closes_for_each_line_component(case):
    p = CASES[case]()
    rng = np.random.default_rng(3)
    c = list(model.constants(p))
    u = list(model.default_inputs(p))
    names = [n for n in p.circuit.names() if n in ("ls_line", "hose", "relief")]
    for k in range(4):
        x = _relief_regions(p, _op_state(p, rng, spread=0.3), 1 + k % 2)  # relief open
        pw = p.system.power(list(x), u, c, FLOAT)
        for name in names:
            t = pw[name]
            lhs = t["port_in"] + t.get("supplied", 0.0)
            rhs = t["stored"] + t["loss"] + t["useful"]
            size = sum(abs(t[key]) for key in ("port_in", "stored", "loss"))
            assert size > 1e-3, (case, name)  # nothing trivially zero
            assert abs(lhs - rhs) <= 1e-12 * size, (case, name, k, t)
            assert t["loss"] >= -1e-12 * size


# ---------------------------------------------------------------------- (d) bad values
@pytest.mark.parametrize(
    "key, value",
    [
        ("ls_line.nozzle_diameter", -1e-3),
        ("ls_line.nozzle_diameter", 0.0),
        ("ls_line.bleed_diameter", -1e-4),
        ("ls_line.volume", 0.0),
        ("ls_line.discharge_coefficient", 1.5),
        ("hose.inner_diameter", -0.01),
        ("hose.wall_thickness", 0.0),
        ("relief.gradient", -1.0),
        ("relief.cracking_pressure", 0.0),
    ],
)
def test_bad_values_name_component_and_key(key, value):
    p = params(ls_line(), hose(), relief())
    with pytest.raises(LspumpError) as err:
        p.replace(**{key: value})
    assert key in str(err.value)
    assert err.value.argument == key


@pytest.mark.parametrize(
    "make, key",
    [
        (lambda: ls_line(segments=0), "ls_line.segments"),
        (lambda: hose(segments=0), "hose.segments"),
        (lambda: hose(inertance=False, resistance=False), "hose.resistance"),
        (lambda: relief(lag="yes"), "relief.lag"),
    ],
)
def test_bad_options_name_component_and_key(make, key):
    with pytest.raises(LspumpError) as err:
        params(make())
    assert err.value.argument == key
    assert key.split(".")[1] in str(err.value)
    if key == "hose.resistance":
        assert "V_pd" in str(err.value)


def test_segmented_ls_line_needs_length_and_diameter():
    """Checked when the circuit is validated (Component.check_values), before any use."""
    with pytest.raises(LspumpError) as err:
        params(ls_line(segments=2))
    assert err.value.argument == "ls_line.length"
    with pytest.raises(LspumpError, match="ls_line.inner_diameter"):
        params(ls_line({"length": 2.0}))  # one of the two given, not the other


# ---------------------------------------------------------------------- (e) thesis recovered
def test_negligible_ls_line_gives_the_thesis_operating_point():
    """A huge nozzle, no bleed and a tiny volume: the line is a fast first-order lag with unit
    gain, so the system settles on the thesis's trim (Newton on the thesis's own circuit)."""
    p = params(ls_line({"nozzle_diameter": 5e-3, "bleed_diameter": 0.0, "volume": 1e-9}))
    r = lspump.simulate(p, t_end=10.0)
    xf = r.final_state
    op = dict(zip(model.state_names(THESIS), lspump.trim(THESIS).state))
    for name in ("x1", "x2", "x3", "x6", "x8"):
        assert xf[name] == pytest.approx(op[name], rel=1e-6), name
    assert xf["x4"] == pytest.approx(op["x4"], rel=1e-6)
    assert xf["ls_line.p"] == pytest.approx(xf["x3"], rel=1e-9)


def test_bleed_lowers_the_valve_margin_by_the_divider_drop():
    """With a bleed the PDFCV senses the divider's pressure (the corrected divider of the load
    pressure at rest), so the pump holds x1 - ls_line.p near the thesis's margin and the
    margin across the FCV, x1 - x3, falls by the divider's drop x3 A_b²/(A_n² + A_b²): the
    well-known cost of a bleed (more flow would need a larger margin setting)."""
    p = params(ls_line({"nozzle_diameter": 1.0e-3, "bleed_diameter": 0.5e-3}))
    r = lspump.simulate(p, t_end=10.0)
    xf = r.final_state
    an2, ab2 = 1.0e-3**4, 0.5e-3**4
    sharp, shift = divider(xf["x3"], 1.0e-3, 0.5e-3)
    assert abs(shift) > 50.0  # Δp_n = 0.5 MPa: the regularisation shows
    assert xf["ls_line.p"] == pytest.approx(sharp + shift, rel=1e-7)
    op = dict(zip(model.state_names(THESIS), lspump.trim(THESIS).state))
    margin_thesis = op["x1"] - op["x3"]
    # the PDFCV's spring and flow force shift its setting with x1 by under 1 %
    assert xf["x1"] - xf["ls_line.p"] == pytest.approx(margin_thesis, rel=1e-2)
    drop = xf["x3"] * ab2 / (an2 + ab2)
    assert drop > 0.2 * margin_thesis
    assert xf["x1"] - xf["x3"] == pytest.approx(margin_thesis - drop, abs=1e-2 * margin_thesis)
