"""flow_breakdown: the named flows and forces are the ODE's own terms (continuity closes)."""

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model import equations as M
from lspump.model import sets as P
from lspump.solve import operating_point as O


def _states(p, n=6, seed=3):
    """Operating point plus random states on both valve branches, above the pressure floor."""
    rng = np.random.default_rng(seed)
    x0 = O.trim(p).state
    xs = [x0]
    names = M.state_names(p)
    for _ in range(n):
        x = x0.copy()
        for i, k in enumerate(names):
            if k in ("x1", "x2", "x3"):
                x[i] = abs(x0[i]) * (1 + 0.3 * rng.standard_normal()) + 2e5
            elif k == "x4":
                x[i] = p.x_null + 4e-4 * rng.standard_normal()
            elif k in ("x5", "x7"):
                x[i] = 1e-2 * rng.standard_normal()
            elif k == "x6":
                x[i] = p.y_max * rng.uniform(0.1, 0.9)
            else:
                x[i] = x0[i] * (1 + 0.2 * rng.standard_normal())
        xs.append(x)
    return xs


def _close(a, b, tol=1e-10):
    assert abs(a - b) <= tol * max(abs(a), abs(b), 1e-300) or abs(a - b) < 1e-300


CASES = [
    ("thesis", {}),
    ("thesis-scenario2", {}),
    ("thesis-scenario3", {}),
    ("table2", {}),
    ("thesis", {"leak_discharge": 1e-12, "leak_control": 3e-13, "ls_droop": 0.05}),
    (
        "thesis-scenario2",
        {
            "leak_discharge": 1e-12,
            "leak_control": 3e-13,
            "damping_length_supply": -5e-3,
            "damping_length_tank": 7e-3,
            "Re_critical": 150.0,
            "spool_overlap": 3e-5,
        },
    ),
    (
        "table2",
        {
            "leak_discharge": 2e-12,
            "Re_critical": 12.0,
            "spool_overlap": 1e-5,
            "damping_length_tank": 7e-3,
        },
    ),
]


@pytest.mark.parametrize("name,over", CASES)
def test_each_volume_rate_is_beta_over_v_times_the_sum_of_its_flows(name, over):
    p = P.load(name, over)
    for x in _states(p):
        fb = M.flow_breakdown(p, x)
        f = M.rhs(p, x)
        idx = {k: i for i, k in enumerate(M.state_names(p))}
        net_d = fb["q_pump"] - fb["q_fcv"] - fb["q_bias_piston"] - fb["q_leak_discharge"]
        net_c = (
            fb["q_meter_supply"]
            - fb["q_meter_tank"]
            - fb["q_ksva"]
            - fb["q_control_piston"]
            - fb["q_leak_control"]
        )
        # named flows sum to the volumes' net inflows (to rounding of the terms)
        scale_d = max(abs(fb["q_pump"]), abs(fb["q_fcv"]), abs(fb["q_bias_piston"]))
        scale_c = max(
            abs(fb["q_meter_supply"]),
            abs(fb["q_meter_tank"]),
            abs(fb["q_ksva"]),
            abs(fb["q_control_piston"]),
        )
        assert abs(net_d - fb["net_discharge"]) <= 1e-12 * scale_d
        assert abs(net_c - fb["net_control"]) <= 1e-12 * scale_c
        assert (
            abs(fb["q_meter_supply"] - fb["q_meter_tank"] - fb["q_ksva"] - fb["q_pdfcv"])
            <= 1e-12 * scale_c
        )
        # the ODE (compiled CasADi, independent evaluation) is beta/V times those sums
        _close(f[idx["x1"]], p.beta / p.V_pd * fb["net_discharge"])
        _close(f[idx["x2"]], p.beta / p.V_c * fb["net_control"])
        if p.load_model == "motor":
            _close(f[idx["x3"]], p.beta / p.V_L * (fb["q_fcv"] - fb["q_motor"]))
            _close(f[idx["x8"]], (fb["T_motor"] - fb["T_damping_motor"]) / p.J_m)
        # force balances of the spool (Eq. 12) and the actuator (Eq. 21)
        _close(
            f[idx["x5"]] * p.m_spool,
            fb["F_pressure_spool"]
            - fb["F_spring_spool"]
            - fb["F_damping_spool"]
            + fb["F_flow_spool"]
            + fb["F_stop_spool"]
            + fb["F_transient_spool"],
        )
        _close(
            f[idx["x7"]] * (p.m_1 + p.m_2),
            fb["F_control_piston"]
            - fb["F_bias_piston"]
            - fb["F_spring_actuator"]
            - fb["F_damping_actuator"]
            - fb["F_swivel"]
            + fb["F_stop_actuator"],
        )


def test_closed_forms_at_the_operating_point():
    p = P.load("thesis", {"leak_discharge": 1e-12})
    op = O.trim(p)
    fb = M.flow_breakdown(p, op.state)
    x1, x2, x3 = op.state[:3]
    assert fb["q_leak_discharge"] == pytest.approx(1e-12 * x1, rel=1e-15)
    assert fb["q_fcv"] == pytest.approx(p.A_o * p.C_d * np.sqrt(2 * (x1 - x3) / p.rho), rel=1e-5)
    # at rest the pump supplies the load and the leak; the control chamber is balanced
    assert fb["q_pump"] == pytest.approx(fb["q_fcv"] + fb["q_leak_discharge"], rel=1e-9)
    assert fb["q_meter_supply"] == pytest.approx(fb["q_ksva"], rel=1e-9)
    assert fb["q_meter_tank"] == 0.0
    assert set(fb) == set(M.FLOW_BREAKDOWN_KEYS)


def test_testbed_keys_and_bad_state():
    p = P.load("table2")
    x = O.trim(p).state
    fb = M.flow_breakdown(p, x)
    assert "q_motor" not in fb and fb["p_load"] == 0.0
    with pytest.raises(LspumpError, match="must be 6 numbers"):
        M.flow_breakdown(p, np.zeros(8))
