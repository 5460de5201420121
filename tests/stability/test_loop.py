"""Loop breaking (Eq. 32): G(s) against Eqs. 30-31, positive-loop closure, the printed App. B Jacobian."""

import math

import numpy as np
import pytest
from helpers import quad_roots

from lspump.model import sets as P
from lspump.solve import linearization as Lz
from lspump.solve import operating_point as O
from lspump.stability import describing as D
from lspump.stability import loop as L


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
    reconciliation R6, drives that case). What lspump computes is pinned; the spool stiffness
    pair s^2+200s+2.545e7 agrees."""
    G = L.loop_transfer(op1, "spool")
    assert G.routed == ("x2",)
    poles = G.poles
    r = quad_roots(200, 2.545e7)[0]
    assert np.min(np.abs(poles - r)) / abs(r) < 1e-3
    assert G.open_loop_rhp_poles == 0
    assert G.gain == pytest.approx(1.289e8, rel=1e-3)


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
