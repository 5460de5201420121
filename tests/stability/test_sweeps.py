"""Design sweeps: the stability boundary against independent trims, parsing, errors."""

import numpy as np
import pytest
from helpers import central_difference_jacobian

from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model import sets as P
from lspump.solve import operating_point as O
from lspump.stability.sweeps import parse_range, sweep


def test_parse_range_units_and_log():
    k, v = parse_range("margin=18bar:26bar:5")
    assert k == "margin" and v[0] == pytest.approx(1.8e6) and v[-1] == pytest.approx(2.6e6)
    k, v = parse_range("A_o=1e-5:1e-4:3:log")
    assert v[1] == pytest.approx(np.sqrt(1e-9))
    for bad in ("margin", "margn=1:2:3", "margin=1:2", "margin=1:2:x", "margin=1:2:3:lin"):
        with pytest.raises(LspumpError):
            parse_range(bad)


def test_sweep_stability_boundary_against_finite_difference_eigenvalues():
    """The scenario-2 direction: shrinking the control piston destabilises the pump; the
    boundary lies between 0.4 and 0.5. Independent of the sweep's AD linearization: at each
    design's (checked) equilibrium the eigenvalues of a central-difference Jacobian of the
    plain right-hand side give the verdict, the largest real part and the plotted points; the
    spool-case limit-cycle frequency satisfies the harmonic balance Im G(jw) = 0 with G built
    here from that Jacobian (the loop broken at df2/dx4, docs/reconciliations.md R7)."""
    base = P.load("thesis")
    areas = (0.34, 0.4, 0.5, 1.0)
    res = sweep(base, {"area_factor_control": list(areas)})
    assert [r["stable"] for r in res.rows] == [False, False, True, True]
    fd_eigs = []
    for a, row in zip(areas, res.rows, strict=True):
        p = base.replace(area_factor_control=a)
        x = O.trim(p).state
        f = np.array(model.rhs_float(x, list(model.default_inputs(p)), list(model.constants(p))))
        assert np.all(np.abs(f / model.state_scale(p)) < 1e-8)  # an equilibrium [1/s]
        J = central_difference_jacobian(p, x)
        ev = np.linalg.eigvals(J)
        fd_eigs.append(ev)
        assert row["stable"] == bool(np.all(ev.real < 0)), a
        # central differences (h = 1e-6 of each state's scale): ~1e-6 of the eigenvalue
        crit = ev[np.argmax(ev.real)]
        assert row["max_real_eig"] == pytest.approx(crit.real, abs=1e-6 * abs(crit)), a
        if row["spool_lc_hz"] is not None:
            w = 2 * np.pi * row["spool_lc_hz"]
            A = J.copy()
            B = np.zeros((8, 1))
            B[1, 0], A[1, 3] = J[1, 3], 0.0
            C = np.zeros((1, 8))
            C[0, 3] = 1.0
            g = (C @ np.linalg.solve(1j * w * np.eye(8) - A, B)).item()
            assert abs(g.imag) < 1e-5 * abs(g) and g.real > 1.0, (a, g)  # G N = 1, 0 < N <= 1
    assert res.rows[0]["spool_lc_hz"] is not None  # scenario 2's spool cycle (never skipped)
    fig = res.plot_root_locus()
    plotted = np.vstack([np.asarray(c.get_offsets()) for c in fig.axes[0].collections])
    expected = np.concatenate(fd_eigs)
    assert plotted.shape == (expected.size, 2)
    for re_, im_ in plotted:  # every plotted point is a finite-difference eigenvalue
        assert np.min(np.abs(expected - complex(re_, im_))) <= 1e-6 * abs(complex(re_, im_))


def test_sweep_reports_designs_without_equilibrium():
    res = sweep(P.load("thesis"), {"area_factor_bias": [0.5, 1.0]})
    assert res.rows[0]["branch"] == "lower" and res.rows[1]["branch"] == "upper"
    assert "no linear range" in res.rows[0]["note"]
    with pytest.raises(LspumpError, match="at least one"):
        sweep(P.load("thesis"), {})
