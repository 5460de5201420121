"""Linearization, loop-broken G(s) against Eqs. 30-31, describing functions, Nyquist vs
eigenvalues, python-control cross-check."""

import math

import control
import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model import sets as P
from lspump.solve import linearization as Lz
from lspump.solve import operating_point as O
from lspump.stability import describing as D
from lspump.stability import loop as L


@pytest.fixture(scope="module")
def op1():
    return O.trim(P.load("thesis"))


def quad_roots(b, c):
    return np.roots([1, b, c])


def test_eq31_actuator_case_reproduced(op1):
    """Eq. 31: gain 3.883e5; poles -91.71, +0.172, s^2+19.95s+113.5, s^2+34.25s+7.729e5,
    s^2+92.54s+2.543e7; zeros +4471, s^2+14.72s+500.1, s^2+5377s+4.968e7."""
    G = L.loop_transfer(op1, "actuator")
    assert G.routed == ("x1",)
    assert G.gain == pytest.approx(3.883e5, rel=0.01)
    poles = G.poles
    for target in [-91.71, *quad_roots(19.95, 113.5)]:  # slow poles: 1 %
        assert np.min(np.abs(poles - target)) / abs(target) < 0.01
    for b, c in [(34.25, 7.729e5), (92.54, 2.543e7)]:  # fast pairs: frequency to 0.5 %
        r = quad_roots(b, c)[0]
        k = np.argmin(np.abs(np.abs(poles.imag) - abs(r.imag)))
        assert abs(abs(poles[k].imag) - abs(r.imag)) / abs(r.imag) < 5e-3
    # the small unstable real pole: thesis +0.172, lspump +0.125 (pinned; see docs/stability.md)
    rhp = poles[poles.real > 0]
    assert rhp.size == 1 and rhp[0].real == pytest.approx(0.1248, rel=0.01)
    zeros = G.zeros
    assert np.min(np.abs(zeros - quad_roots(14.72, 500.1)[0])) / math.sqrt(500.1) < 0.02
    rz = zeros[(zeros.real > 0) & (np.abs(zeros.imag) < 1e-6)]
    assert rz.size == 1 and rz[0].real == pytest.approx(4471, rel=0.05)  # lspump 4620
    fast = zeros[np.abs(zeros) > 5000]
    assert np.abs(fast[0]) ** 2 == pytest.approx(4.968e7, rel=0.05)  # lspump 4.80e7


def test_eq30_spool_case_pinned(op1):
    """Eq. 30 is NOT reproduced by the exact model: its slow poles (+15.85,
    s^2-67.05s+7.721e5) are unstable, lspump's are stable (the printed App. B Jacobian,
    NOTES item 6, drives that case). What lspump computes is pinned; the spool stiffness
    pair s^2+200s+2.545e7 agrees."""
    G = L.loop_transfer(op1, "spool")
    assert G.routed == ("x2",)
    poles = G.poles
    r = quad_roots(200, 2.545e7)[0]
    assert np.min(np.abs(poles - r)) / abs(r) < 1e-3
    assert G.open_loop_rhp_poles == 0
    assert G.gain == pytest.approx(1.289e8, rel=1e-3)


@pytest.mark.parametrize("name", ["thesis", "thesis-scenario2", "thesis-scenario3",
                                  "appendix-c"])
@pytest.mark.parametrize("case", ["actuator", "spool"])
def test_positive_loop_closure_gives_jacobian_eigenvalues(name, case):
    op = O.trim(P.load(name))
    G = L.loop_transfer(op, case)
    np.testing.assert_allclose(np.sort_complex(G.closed_loop_poles(1.0)),
                               np.sort_complex(np.linalg.eigvals(op.jacobian())),
                               rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("name", ["thesis", "thesis-scenario2", "appendix-c"])
@pytest.mark.parametrize("case", ["actuator", "spool"])
def test_nyquist_verdict_agrees_with_eigenvalues(name, case):
    op = O.trim(P.load(name))
    G = L.loop_transfer(op, case)
    w = D.frequency_grid(G)
    assert D.nyquist_closed_loop_stable(G, 1.0, w, G.freqresp(w)) == op.stable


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
    resp = control.describing_function_response(H, control.saturation_nonlinearity(a), amps,
                                                omega, refine=True)
    ws = [w for _, w in resp.intersections]
    assert any(abs(w - stable[0].omega) / stable[0].omega < 0.01 for w in ws), ws
    As = [A for A, w in resp.intersections if abs(w - stable[0].omega) / stable[0].omega < 0.01]
    assert As[0] == pytest.approx(stable[0].amplitude, rel=0.02)


def test_scenario_verdicts():
    s1a = D.analyze(G := L.loop_transfer(O.trim(P.load("thesis")), "actuator"), D.saturation_for(G))
    assert s1a.intersections == []  # thesis Fig. 42: no intersection
    s2a = D.analyze(G := L.loop_transfer(O.trim(P.load("thesis-scenario2")), "actuator"),
                    D.saturation_for(G))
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


def test_linearize_statespace_and_appendix_b_table(op1):
    lin = Lz.linearize(op1.params, op1)
    ss = lin.to_statespace()
    assert ss.nstates == 8 and ss.ninputs == 2 and ss.noutputs == 10
    np.testing.assert_allclose(np.sort_complex(ss.poles()), np.sort_complex(op1.eigenvalues),
                               rtol=1e-8)
    tab = Lz.jacobian_comparison(op1.params, op1)
    row = tab.set_index("entry")
    assert row.loc["df1/dx6", "rel_diff"] < 1e-3  # unchanged entries agree
    assert row.loc["df5/dx4", "rel_diff"] < 1e-3
    assert row.loc["df2/dx1", "rel_diff"] > 0.5  # x4o in place of the opening
    assert "K_SVA" in row.loc["df5/dx1", "reason"]


class _Zpk:
    """Minimal G for filtering_metrics: a printed zpk transfer function."""

    def __init__(self, k, zeros, poles):
        self.k, self.z, self.poles = k, np.asarray(zeros), np.asarray(poles, dtype=complex)

    def freqresp(self, w):
        s = 1j * np.asarray(w, float)
        return np.array([self.k * np.prod(x - self.z) / np.prod(x - self.poles) for x in s])


def test_filtering_verdict_on_the_printed_eqs_30_31():
    """Ch. 6.2: Eq. 30 (PDFCV) violates the hypothesis, Eq. 31 (actuator) satisfies it."""
    eq30 = _Zpk(-2.655e9, [-311.3, *np.roots([1, 19.87, 578.8]), *np.roots([1, -223.4, 1.112e5])],
                [-85.52, 15.85, *np.roots([1, 35.65, 379.9]), *np.roots([1, -67.05, 7.721e5]),
                 *np.roots([1, 200, 2.545e7])])
    eq31 = _Zpk(3.883e5, [4471, *np.roots([1, 14.72, 500.1]), *np.roots([1, 5377, 4.968e7])],
                [-91.71, 0.172, *np.roots([1, 19.95, 113.5]), *np.roots([1, 34.25, 7.729e5]),
                 *np.roots([1, 92.54, 2.543e7])])
    f30 = D.filtering_metrics(eq30, None)
    f31 = D.filtering_metrics(eq31, None)
    assert f30["peak_to_dc"] == pytest.approx(0.287, rel=0.02) and not f30["holds"]
    assert f31["peak_to_dc"] < 1e-3 and f31["holds"]


def test_verification_confirms_scenario2_spool_prediction():
    from lspump.stability.verification import verify

    G = L.loop_transfer(O.trim(P.load("thesis-scenario2")), "spool")
    v = verify(D.analyze(G, D.saturation_for(G)))
    loop_row, nl_row = v.rows()
    assert loop_row["verdict"] == "confirmed" and nl_row["verdict"] == "confirmed"
    # loop simulation reproduces the DF prediction closely (frequency 0.1 %, amplitude 2 %)
    assert abs(loop_row["frequency_error"]) < 1e-3 and abs(loop_row["amplitude_error"]) < 0.02
    # the nonlinear model: 47.5 Hz (+8 %), amplitude far smaller than predicted
    assert nl_row["measured_hz"] == pytest.approx(47.51, rel=2e-3)


def test_verification_scenario3_actuator_loop_diverges():
    """Thesis Fig. 52 style: a loop whose unstable mode the saturation cannot reach diverges."""
    from lspump.stability.verification import verify

    G = L.loop_transfer(O.trim(P.load("thesis-scenario3")), "actuator")
    v = verify(D.analyze(G, D.saturation_for(G)))
    assert v.loop.diverged and v.nonlinear.sustained
    assert v.nonlinear.frequency_hz == pytest.approx(4.585, rel=0.01)
    assert v.rows()[1]["verdict"] == "oscillation without prediction"


def test_linear_against_nonlinear_ch42(op1):
    """Ch. 4.2's three checks with the exact Jacobian: every state matches (the thesis needed
    hand adjustments of its printed Jacobian)."""
    from lspump.stability.verification import compare_linear_nonlinear

    cmp = compare_linear_nonlinear(op1, t_end=1.0)
    rows = {r["state"]: r for r in cmp.rows()}
    assert all(r["verdict"] == "match" for r in rows.values()), rows
    assert max(r["transient_nrms"] for r in rows.values()) < 1e-3
    assert rows["x7"]["slope_rel_diff"] < 1e-4


def test_study_and_report(tmp_path):
    from lspump.report.study import write_report
    from lspump.study.scenarios import run_study

    st = run_study("scenario1", t_end=1.0)
    d = st.to_dict()
    assert d["parameter_set"] == "thesis" and len(d["cases"]) == 2
    assert all(c["analysis"]["intersections"] == [] for c in d["cases"])
    out = write_report(st, tmp_path / "s1.html")
    text = out.read_text()
    assert text.count("data:image/png;base64,") >= 8 and "http" not in text.split("<body>")[1]
    assert "no intersection" in text or "(none)" in text


def test_eq30_comes_from_the_printed_appendix_b_jacobian(op1):
    """With the App. B partials as printed, the spool-case G(s) has Eq. 30's slow structure:
    poles +15.85 (lspump +16.8), s^2+35.65s+379.9 (s^2+36.16s+391.3), -85.52 (-85.58), an
    unstable pair near 878.7 rad/s; zeros s^2+19.87s+578.8 (s^2+20.84s+585.4). It then finds
    the thesis's single (false) intersection and flags the filtering violation (Ch. 6.1-6.2)."""
    G = L.loop_transfer(op1, "spool", A=Lz.appendix_b_jacobian(op1.params, op1))
    poles = G.poles
    rhp_real = poles[(poles.real > 0) & (np.abs(poles.imag) < 1e-9)]
    assert rhp_real.size == 1 and rhp_real[0].real == pytest.approx(15.85, rel=0.08)
    for target in [-85.52, *quad_roots(35.65, 379.9)]:
        assert np.min(np.abs(poles - target)) / abs(target) < 0.05
    pair = poles[(np.abs(poles.imag) > 800) & (np.abs(poles.imag) < 1000)]
    assert np.all(pair.real > 0) and abs(pair[0].imag) == pytest.approx(878.7, rel=2e-3)
    assert np.min(np.abs(G.zeros - quad_roots(19.87, 578.8)[0])) / math.sqrt(578.8) < 0.03
    res = D.analyze(G, D.saturation_for(G))
    assert len(res.intersections) == 1 and not res.filtering["holds"]
    assert res.filtering["peak_to_dc"] > 0.5


def _third_order_loop(K):
    """Positive loop G(s) = -K/(s+1)^3: G(j√3) = K/8 (real), the classic closed-form case."""
    sys = control.ss(control.tf([-K], [1, 3, 3, 1]))
    return L.LoopTransfer("test", "y", (), np.asarray(sys.A), np.asarray(sys.B),
                          np.asarray(sys.C), None)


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
