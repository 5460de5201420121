"""Loop breaking (Eq. 32): G(s) against Eqs. 30-31, positive-loop closure, the printed App. B Jacobian."""

import math

import numpy as np
import pytest
from helpers import (
    assert_documented_difference,
    assert_printed,
    central_difference_jacobian,
    quad_roots,
)

from lspump.model import sets as P
from lspump.solve import linearization as Lz
from lspump.solve import operating_point as O
from lspump.stability import describing as D
from lspump.stability import loop as L


def test_eq31_actuator_case_reproduced(op1):
    """Eq. 31: gain 3.883e5; poles -91.71, +0.172, s^2+19.95s+113.5, s^2+34.25s+7.729e5,
    s^2+92.54s+2.543e7; zeros +4471, s^2+14.72s+500.1, s^2+5377s+4.968e7. Reproduced except
    three numbers whose difference is documented (docs/reconciliations.md R12) and asserted:
    the RHP zero (+3.34 %), the fast zero pair's c (-3.39 %), the small RHP pole (-27.4 %)."""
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
    # the small unstable real pole: thesis +0.172, lspump +0.1248 (R12)
    rhp = poles[poles.real > 0]
    assert rhp.size == 1 and np.abs(rhp[0].imag) < 1e-9
    assert_documented_difference(rhp[0].real, "0.172", "-27.4", "R12")
    zeros = G.zeros
    assert np.min(np.abs(zeros - quad_roots(14.72, 500.1)[0])) / math.sqrt(500.1) < 0.02
    rz = zeros[(zeros.real > 0) & (np.abs(zeros.imag) < 1e-6)]
    assert rz.size == 1
    assert_documented_difference(rz[0].real, "4471", "+3.34", "R12")
    fast = zeros[np.abs(zeros) > 5000]
    assert fast.size == 2
    assert_documented_difference(np.abs(fast[0]) ** 2, "4.968e7", "-3.39", "R12")
    # R12's evidence: with the printed App. B partials the two zeros come within 0.9 %
    Gb = L.loop_transfer(op1, "actuator", A=Lz.appendix_b_jacobian(op1.params, op1))
    zb = Gb.zeros
    assert_documented_difference(zb[zb.real > 0][0].real, "4471", "+0.37", "R12")
    assert_documented_difference(np.abs(zb[np.abs(zb) > 5000][0]) ** 2, "4.968e7", "+0.85", "R12")


def test_eq30_spool_case_not_from_the_exact_model(op1):
    """Eq. 30 is NOT reproduced by the exact model: its slow poles (+15.85,
    s^2-67.05s+7.721e5) are unstable, lspump's are stable (the printed App. B Jacobian,
    reconciliation R6, drives that case). What lspump computes is checked against an
    independent finite-difference linearization; the spool stiffness pair s^2+200s+2.545e7
    agrees with Eq. 30."""
    G = L.loop_transfer(op1, "spool")
    assert G.routed == ("x2",)
    poles = G.poles
    r = quad_roots(200, 2.545e7)[0]
    assert np.min(np.abs(poles - r)) / abs(r) < 1e-3
    assert G.open_loop_rhp_poles == 0
    # the zpk gain is the first non-zero Markov parameter C A'^(r-1) B (r: relative degree),
    # here from a central-difference Jacobian of the plain right-hand side (loop broken at
    # df2/dx4 as in R7): independent of the AD Jacobian behind G
    J = central_difference_jacobian(op1.params, op1.state)
    A, B, C = J.copy(), np.zeros(8), np.zeros(8)
    B[1], A[1, 3], C[3] = J[1, 3], 0.0, 1.0
    r = len(G.poles) - len(G.zeros)
    markov = [C @ np.linalg.matrix_power(A, i) @ B for i in range(r)]
    assert markov[:-1] == [0.0] * (r - 1)
    assert G.gain == pytest.approx(markov[-1], rel=1e-6)  # central differences: ~1e-10 here
    assert_printed(G.gain, "1.289e8", "docs/stability.md")


@pytest.mark.parametrize("name", ["thesis", "thesis-scenario2", "thesis-scenario3", "appendix-c"])
@pytest.mark.parametrize("case", ["actuator", "spool"])
def test_positive_loop_closure_gives_jacobian_eigenvalues(name, case):
    op = O.trim(P.load(name))
    G = L.loop_transfer(op, case)
    np.testing.assert_allclose(
        np.sort_complex(G.closed_loop_poles(1.0)),
        np.sort_complex(np.linalg.eigvals(op.jacobian())),
        rtol=1e-6,
        atol=1e-6,
    )


def test_eq30_comes_from_the_printed_appendix_b_jacobian(op1):
    """With the App. B partials as printed, the spool-case G(s) has Eq. 30's slow structure:
    poles +15.85 (lspump +16.80: +6.00 %, docs/reconciliations.md R12), s^2+35.65s+379.9
    (s^2+36.16s+391.3), -85.52 (-85.58), an unstable pair near 878.7 rad/s; zeros
    s^2+19.87s+578.8 (s^2+20.84s+585.35: natural frequency +0.56 %, R12). It then finds the
    thesis's single (false) intersection and flags the filtering violation (Ch. 6.1-6.2)."""
    G = L.loop_transfer(op1, "spool", A=Lz.appendix_b_jacobian(op1.params, op1))
    poles = G.poles
    rhp_real = poles[(poles.real > 0) & (np.abs(poles.imag) < 1e-9)]
    assert rhp_real.size == 1
    assert_documented_difference(rhp_real[0].real, "15.85", "+6.00", "R12")
    for target in [-85.52, *quad_roots(35.65, 379.9)]:
        assert np.min(np.abs(poles - target)) / abs(target) < 0.05
    pair = poles[(np.abs(poles.imag) > 800) & (np.abs(poles.imag) < 1000)]
    assert np.all(pair.real > 0) and abs(pair[0].imag) == pytest.approx(878.7, rel=2e-3)
    zp = G.zeros[(np.abs(G.zeros) < 100) & (G.zeros.imag > 0)]
    assert zp.size == 1
    assert_documented_difference(abs(zp[0]), "24.058", "+0.56", "R12")  # sqrt(578.8)
    res = D.analyze(G, D.saturation_for(G))
    assert len(res.intersections) == 1 and not res.filtering["holds"]
    assert res.filtering["peak_to_dc"] > 0.5
