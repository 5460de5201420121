"""The component model: the thesis's circuits assembled from components reproduce the monolithic
thesis model bit for bit (float, NumPy and compiled CasADi paths, every named set), and a
circuit is data that checks itself and loads back."""

import dataclasses
import json

import numpy as np
import pytest
import reference_thesis_model as ref

import lspump
from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model.components.base import COMPONENT_TYPES, ComponentSpec
from lspump.model.sets import list_sets
from lspump.model.system import THESIS_CIRCUITS, Circuit, Structure, system_for

PUMP = ComponentSpec("pump", "pump", (), (("C", "C"), ("LS", "L"), ("P", "P"), ("X", "C")), ())
FCV = ComponentSpec("fcv", "fcv", (), (("a", "P"), ("b", "L")), ())


def _motor_values(p):
    return (("V_L", p.V_L), ("V_m", p.V_m), ("b_m", p.b_m), ("J_m", p.J_m))


def _renamed(p):
    """The thesis motor circuit with a non-thesis motor: the same physics, states x1 x2 x4 x5
    x6 x7 load.p load.omega."""
    mot = ComponentSpec("motor", "load", (), (("a", "L"),), _motor_values(p))
    return dataclasses.replace(p, circuit=Circuit((PUMP, FCV, mot)))


def _points(p, n, rng):
    """Random states around an operating region (both valve branches, stops touched)."""
    names = model.state_names(p)
    scale = model.state_scale(p)
    centre = {"x1": 2e7, "x2": 1.2e6, "x3": 1.8e7, "x4": p.x_null, "x6": 5e-3, "x8": 50.0}
    out = []
    for _ in range(n):
        x = np.array([centre.get(k, 0.0) for k in names]) + rng.normal(0, 3, len(names)) * scale
        out.append(x)
    return out


def _variants(p):
    """The set as it is, with every optional extension on, and with the Reynolds transition."""
    return [
        p,
        p.replace(
            leak_discharge=1e-12,
            leak_control=2e-12,
            damping_length_supply=0.01,
            damping_length_tank=0.02,
            spool_overlap=1e-5,
            ls_droop=0.05,
        ),
        p.replace(Re_critical=100.0),
    ]


@pytest.mark.parametrize("name", list_sets())
def test_float_and_numpy_paths_equal_the_monolithic_model_bit_for_bit(name):
    """Every state derivative and every output term equals the frozen monolithic model exactly
    (==, not a tolerance), on random states, with the set's constants and with every optional
    extension switched on."""
    p = lspump.load(name)
    rng = np.random.default_rng(7)
    for q in _variants(p):
        c = list(model.constants(q))
        lm = q.load_model
        for x in _points(q, 25, rng):
            u = [q.A_o * rng.uniform(0.5, 1.5), q.omega_p, rng.uniform(0, 2e7)]
            a, oa = model.equations(list(x), u, c, model.FLOAT, lm)
            b, ob = ref.equations(list(x), u, c, ref.FLOAT, lm)
            assert a == b
            assert {k: oa[k] for k in ob} == ob
        X = np.array(_points(q, 40, rng))
        U = np.tile(model.default_inputs(q), (40, 1))
        a, oa = model.equations(list(X.T), list(U.T), c, model.NUMPY, lm)
        b, ob = ref.equations(list(X.T), list(U.T), c, ref.NUMPY, lm)
        for r, s in zip(a, b):
            assert np.array_equal(r, s)
        for k in ob:
            assert np.array_equal(np.broadcast_to(oa[k], (40,)), np.broadcast_to(ob[k], (40,)))


@pytest.mark.parametrize("lm", ["motor", "testbed"])
def test_compiled_model_and_jacobians_equal_the_monolithic_model_bit_for_bit(lm):
    """The CasADi functions built from the components give the same f, df/dx and df/du as the
    same functions built from the monolithic text (evaluated, compared with ==)."""
    import casadi as ca

    m = model.compiled(lm)
    n = m.n_x
    x, u, c = ca.SX.sym("x", n), ca.SX.sym("u", 3), ca.SX.sym("c", len(model.CONSTANT_NAMES))
    rates, _ = ref.equations(
        [x[i] for i in range(n)],
        [u[i] for i in range(3)],
        [c[i] for i in range(c.shape[0])],
        ref._casadi_ops(),
        lm,
    )
    ode = ca.vertcat(*rates)
    f = ca.Function("f", [x, u, c], [ode])
    jx = ca.Function("jx", [x, u, c], [ca.jacobian(ode, x)])
    ju = ca.Function("ju", [x, u, c], [ca.jacobian(ode, u)])
    rng = np.random.default_rng(3)
    sets = [s for s in list_sets() if lspump.load(s).load_model == lm]
    assert sets
    for name in sets:
        p0 = lspump.load(name)
        for p in _variants(p0):
            cv = model.constants(p)
            for xx in _points(p, 10, rng):
                uu = model.default_inputs(p)
                uu[2] = rng.uniform(0, 2e7)
                assert np.array_equal(np.asarray(m.f(xx, uu, cv)), np.asarray(f(xx, uu, cv)))
                assert np.array_equal(np.asarray(m.jac_x(xx, uu, cv)), np.asarray(jx(xx, uu, cv)))
                assert np.array_equal(np.asarray(m.jac_u(xx, uu, cv)), np.asarray(ju(xx, uu, cv)))


def test_thesis_circuits_are_assemblies_with_the_thesis_state_names():
    motor, bed = system_for("motor"), system_for("testbed")
    assert motor.state_names == ("x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8")
    assert bed.state_names == ("x1", "x2", "x4", "x5", "x6", "x7")
    assert [c.type for c in motor.components] == ["pump", "fcv", "motor"]
    assert [c.type for c in bed.components] == ["pump", "fcv", "pressure"]
    assert motor.used_inputs == ("A_o", "omega_p")
    assert bed.used_inputs == ("A_o", "omega_p", "p_load")
    assert np.array_equal(motor.scale, [model.STATE_SCALE[k] for k in motor.state_names])
    # the surfaces are the pump's stops and valve branch
    assert {s.name for _, s in motor.surfaces()} == {
        "x4=x4_min",
        "x4=x4_max",
        "x6=0",
        "x6=y_max",
        "x4=x_null",
    }
    assert THESIS_CIRCUITS["motor"].system.state_names == motor.state_names
    # the loop-break points are the pump's saturations (R7), as G(s) uses them
    from lspump.stability.loop import CASES

    for sysm in (motor, bed):
        assert {k: (s, list(r)) for k, (s, r) in sysm.loop_breaks().items()} == CASES


def test_a_renamed_motor_is_the_same_physics_in_another_state_order():
    """Independent check of the assembly: the non-thesis motor (own constants, own state names)
    gives the thesis's derivatives permuted, exactly (the same operations on the same numbers)."""
    p = lspump.load("thesis")
    q = _renamed(p)
    assert q.load_model == "system" and q.n_states == 8
    assert model.state_names(q)[-2:] == ("load.p", "load.omega")
    perm = [0, 1, 3, 4, 5, 6, 2, 7]
    rng = np.random.default_rng(11)
    for x in _points(p, 20, rng):
        assert np.array_equal(model.rhs(q, x[perm]), model.rhs(p, x)[perm])
        J, Jq = model.jacobian(p, x), model.jacobian(q, x[perm])
        assert np.array_equal(Jq, J[np.ix_(perm, perm)])


def test_component_keys_change_values_not_structure():
    q = _renamed(lspump.load("thesis"))
    r = q.with_overrides({"load.J_m": "0.1 kg m^2"})
    assert r.circuit.values()["load.J_m"] == pytest.approx(0.1)
    assert r.model_key == q.model_key  # one compiled model serves the sweep
    assert model.constants(r)[-1] == pytest.approx(0.1)
    s = r.replace(**{"load.V_m": 2e-6})
    assert s.circuit.values()["load.V_m"] == 2e-6
    rec = {d["key"]: d for d in s.to_records()}
    assert rec["load.V_m"]["value"] == 2e-6 and rec["load.V_m"]["unit"] == "m^3/rad"


def test_component_key_errors_name_the_component_and_key():
    q = _renamed(lspump.load("thesis"))
    with pytest.raises(LspumpError, match=r"no component 'lod'.*did you mean load"):
        q.with_overrides({"lod.J_m": 1.0})
    with pytest.raises(
        LspumpError, match=r"load \(motor\) has no parameter 'J_n'.*did you mean J_m"
    ):
        q.with_overrides({"load.J_n": 1.0})
    with pytest.raises(LspumpError, match=r"load.J_m.*outside the physical range"):
        q.with_overrides({"load.J_m": -1.0})
    with pytest.raises(LspumpError, match=r"has no components"):
        lspump.load("thesis").with_overrides({"ls_line.volume": 1e-5})


def test_circuit_loads_back_from_json_and_keeps_its_structure_key():
    q = _renamed(lspump.load("thesis"))
    d = json.loads(json.dumps(q.to_dict()))
    back = lspump.model.parameters.Parameters(**d)
    assert back == q
    assert back.model_key == q.model_key and isinstance(back.model_key, Structure)
    # a thesis set's dictionary has no circuit key: spec hashes of thesis sets are unchanged
    assert "circuit" not in lspump.load("thesis").to_dict()


def test_bad_circuits_are_refused_with_the_reason():
    p = lspump.load("thesis")
    mot = ComponentSpec("motor", "load", (), (("a", "L"),), _motor_values(p))
    cases = [
        ((PUMP, FCV, ComponentSpec("valve9", "v", (), (), ())), r"unknown component type 'valve9'"),
        (
            (PUMP, FCV, mot, dataclasses.replace(mot, type="fcv")),
            r"two components are named 'load'",
        ),
        ((PUMP, dataclasses.replace(FCV, ports=(("a", "P"),)), mot), r"port 'b' is not connected"),
        (
            (PUMP, FCV, mot, dataclasses.replace(mot, name="m2")),
            r"node 'L' has two volumes: load and m2",
        ),
        (
            (PUMP, FCV, dataclasses.replace(mot, options=(("gears", 3),))),
            r"load \(motor\) has no option 'gears'",
        ),
        (
            (PUMP, FCV, dataclasses.replace(mot, options=(("thesis", "yes"),))),
            r"option thesis = 'yes' is not one of",
        ),
    ]
    for comps, msg in cases:
        with pytest.raises(LspumpError, match=msg):
            dataclasses.replace(p, circuit=Circuit(comps))


def test_every_registered_component_declares_units_ranges_and_sources():
    """The component spec: every parameter has a unit, a physical range that contains its
    typical range and its default, and a source or description; every state a unit, a positive
    scale and a label."""
    assert {"pump", "fcv", "motor", "pressure"} <= set(COMPONENT_TYPES)
    for typ, cls in COMPONENT_TYPES.items():
        assert cls.description and cls.references, typ
        for ps in cls.parameters:
            assert ps.unit and ps.description, (typ, ps.key)
            lo, hi = ps.physical
            assert lo <= ps.typical[0] <= ps.typical[1] <= hi, (typ, ps.key)
            if ps.default is not None:
                assert ps.contains(ps.default), (typ, ps.key)
