"""Describing functions (Eq. 29, App. A), intersections, Nyquist vs eigenvalues, filtering, python-control cross-check."""

import math

import control
import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model import sets as P
from lspump.solve import operating_point as O
from lspump.stability import describing as D
from lspump.stability import loop as L


@pytest.mark.parametrize("name", ["thesis", "thesis-scenario2", "appendix-c"])
@pytest.mark.parametrize("case", ["actuator", "spool"])
def test_nyquist_verdict_agrees_with_eigenvalues(name, case):
    op = O.trim(P.load(name))
    G = L.loop_transfer(op, case)
    w = D.frequency_grid(G)
    assert D.nyquist_closed_loop_stable(G, 1.0, G.freqresp(w)) == op.stable


def test_saturation_df_closed_form_and_python_control():
    sat = D.Saturation.centered(0.5, k=2.0)
    A = np.array([0.2, 0.5, 1.0, 3.0])
    assert sat.N(0.2) == 2.0
    r = 0.5 / 3.0
    assert sat.N(3.0) == pytest.approx(4 / np.pi * (np.arcsin(r) + r * np.sqrt(1 - r * r)))
    ref = [control.describing_function(control.saturation_nonlinearity(0.5), a) for a in A]
    np.testing.assert_allclose(D.Saturation.centered(0.5).N(A), np.real(ref), rtol=1e-6)


def test_biased_saturation_equals_numeric_first_harmonic():
    sat = D.Saturation(-0.3, 0.8, k=1.5)
    num = D.StaticNonlinearity(lambda x: 1.5 * np.clip(x, -0.3, 0.8))
    A = np.array([0.1, 0.5, 1.0, 4.0])
    np.testing.assert_allclose(sat.N(A), num.N(A), rtol=1e-5)


def test_dead_zone_df():
    dz = D.DeadZone(0.2, k=1.0)
    num = D.StaticNonlinearity(lambda x: np.sign(x) * np.maximum(np.abs(x) - 0.2, 0))
    A = np.array([0.1, 0.3, 1.0, 10.0])
    np.testing.assert_allclose(dz.N(A), num.N(A), rtol=1e-4, atol=1e-12)
    assert dz.N(0.1) == 0.0 and dz.N(1e6) == pytest.approx(1.0, abs=1e-5)


def test_intersections_agree_with_python_control():
    """Scenario 2, spool case: lspump's intersection vs describing_function_response on -G
    (python-control uses negative feedback: H(jw) = -1/N(A))."""
    op = O.trim(P.load("thesis-scenario2"))
    G = L.loop_transfer(op, "spool")
    sat = D.saturation_for(G, form="symmetric")
    res = D.analyze(G, sat)
    stable = [i for i in res.intersections if i.stable]
    assert len(stable) == 1 and stable[0].omega == pytest.approx(275.5, rel=2e-3)
    # Loeb (local) and the encirclement rule with P = 2 open-loop RHP poles (global) agree
    assert [i.stable for i in res.intersections] == [i.stable_nyquist for i in res.intersections]
    assert stable[0].encirclements == G.open_loop_rhp_poles == 2
    a = sat.hi
    H = -G.tf
    amps = np.geomspace(a * 1.001, a * 50, 400)
    omega = np.geomspace(1, 5000, 4000)
    resp = control.describing_function_response(
        H, control.saturation_nonlinearity(a), amps, omega, refine=True
    )
    ws = [w for _, w in resp.intersections]
    assert any(abs(w - stable[0].omega) / stable[0].omega < 0.01 for w in ws), ws
    As = [A for A, w in resp.intersections if abs(w - stable[0].omega) / stable[0].omega < 0.01]
    assert As[0] == pytest.approx(stable[0].amplitude, rel=0.02)


def test_scenario_verdicts():
    s1a = D.analyze(G := L.loop_transfer(O.trim(P.load("thesis")), "actuator"), D.saturation_for(G))
    assert s1a.intersections == []  # thesis Fig. 42: no intersection
    s2a = D.analyze(
        G := L.loop_transfer(O.trim(P.load("thesis-scenario2")), "actuator"), D.saturation_for(G)
    )
    assert s2a.intersections == []  # thesis: 278 rad/s; not reproduced (docs/stability.md)
    with pytest.raises(LspumpError, match="no linear range"):
        D.saturation_for(L.loop_transfer(O.trim(P.load("thesis-scenario3")), "spool"))


def test_filtering_metrics_scenario2_spool_prediction():
    G = L.loop_transfer(O.trim(P.load("thesis-scenario2")), "spool")
    res = D.analyze(G, D.saturation_for(G))
    f = res.filtering
    assert f["omega_star"] == pytest.approx(275.5, rel=2e-3)  # the stable limit cycle's
    assert f["harmonic_3"] == pytest.approx(0.0119, rel=0.02)
    assert f["harmonic_5"] < f["harmonic_3"] < 0.2 and f["peak_ratio"] < 0.1
    assert f["holds"] is True


class _Zpk:
    """Minimal G for filtering_metrics: a printed zpk transfer function."""

    def __init__(self, k, zeros, poles):
        self.k, self.z, self.poles = k, np.asarray(zeros), np.asarray(poles, dtype=complex)

    def freqresp(self, w):
        s = 1j * np.asarray(w, float)
        return np.array([self.k * np.prod(x - self.z) / np.prod(x - self.poles) for x in s])


def test_filtering_verdict_on_the_printed_eqs_30_31():
    """Ch. 6.2: Eq. 30 (PDFCV) violates the hypothesis, Eq. 31 (actuator) satisfies it."""
    eq30 = _Zpk(
        -2.655e9,
        [-311.3, *np.roots([1, 19.87, 578.8]), *np.roots([1, -223.4, 1.112e5])],
        [
            -85.52,
            15.85,
            *np.roots([1, 35.65, 379.9]),
            *np.roots([1, -67.05, 7.721e5]),
            *np.roots([1, 200, 2.545e7]),
        ],
    )
    eq31 = _Zpk(
        3.883e5,
        [4471, *np.roots([1, 14.72, 500.1]), *np.roots([1, 5377, 4.968e7])],
        [
            -91.71,
            0.172,
            *np.roots([1, 19.95, 113.5]),
            *np.roots([1, 34.25, 7.729e5]),
            *np.roots([1, 92.54, 2.543e7]),
        ],
    )
    f30 = D.filtering_metrics(eq30, None)
    f31 = D.filtering_metrics(eq31, None)
    assert f30["peak_to_dc"] == pytest.approx(0.287, rel=0.02) and not f30["holds"]
    assert f31["peak_to_dc"] < 1e-3 and f31["holds"]


def _third_order_loop(K):
    """Positive loop G(s) = -K/(s+1)^3: G(j√3) = K/8 (real), the classic closed-form case."""
    sys = control.ss(control.tf([-K], [1, 3, 3, 1]))
    return L.LoopTransfer(
        "test", "y", (), np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), None
    )


def test_closed_form_intersection_saturation_stable_deadzone_unstable():
    """G(jw) N(A) = 1 at w = sqrt(3) with N = 8/K. Saturation (N falls with A): a stable
    limit cycle; dead zone (N rises with A): an unstable one (Slotine & Li, Ch. 5)."""
    K = 16.0
    G = _third_order_loop(K)
    sat = D.Saturation.centered(0.1)
    r = D.analyze(G, sat)
    assert len(r.intersections) == 1
    i = r.intersections[0]
    assert i.omega == pytest.approx(math.sqrt(3), rel=1e-9)
    assert i.N == pytest.approx(8 / K, rel=1e-9)
    assert float(sat.N(i.amplitude)) == pytest.approx(0.5, rel=1e-9)
    assert i.stable and i.stable_nyquist
    assert not r.closed_loop_stable and not r.closed_loop_stable_eig  # K = 16 > 8
    dz = D.DeadZone(0.1)
    r2 = D.analyze(G, dz)
    assert len(r2.intersections) == 1
    j = r2.intersections[0]
    assert float(dz.N(j.amplitude)) == pytest.approx(0.5, rel=1e-9)
    assert not j.stable and not j.stable_nyquist
    # below the critical gain there is no intersection for the saturation
    assert D.analyze(_third_order_loop(6.0), sat).intersections == []
