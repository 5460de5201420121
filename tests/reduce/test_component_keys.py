"""Root loci and Routh-Hurwitz take a component's parameter (``COMPONENT.KEY``) like any
parameter set key: checked against eigenvalues from independent trims at the same values."""

from pathlib import Path

import numpy as np
import sympy as sp

import lspump
from lspump.model import equations as model
from lspump.reduce.rlocus import root_locus
from lspump.reduce.routh import symbolic_jacobian

SYSTEM = (
    Path(__file__).resolve().parents[2] / "examples" / "systems" / "thesis_ls_line_cylinder.toml"
)


def test_root_locus_over_a_nozzle_diameter_is_the_trims_eigenvalues():
    """The locus's eigenvalues at each nozzle diameter are those of a central-difference
    Jacobian of the plain-float right-hand side at that design's operating point (the
    cylinder's position, a drift state, left out as a parameter)."""
    from helpers import central_difference_jacobian

    p = lspump.load(SYSTEM)
    values = [0.6e-3, 0.8e-3, 1.0e-3]
    r = root_locus(p, {"ls_line.nozzle_diameter": values})
    (locus,) = r.loci
    assert locus.key == "ls_line.nozzle_diameter" and locus.unit == "m"
    for v, row in zip(values, locus.eigenvalues):
        q = p.replace(**{"ls_line.nozzle_diameter": v})
        op = lspump.trim(q)
        J = central_difference_jacobian(q, op.state)
        keep = [i for i, n in enumerate(model.state_names(q)) if n not in op.fixed]
        ev = np.linalg.eigvals(J[np.ix_(keep, keep)])
        got, ref = np.sort_complex(np.asarray(row)), np.sort_complex(ev)
        assert got.shape == ref.shape
        assert np.allclose(got, ref, rtol=1e-4, atol=1e-4 * np.abs(ref).max())


def test_routh_symbol_may_be_a_component_key():
    """The symbolic Jacobian with ls_line.volume a symbol, at its nominal value, equals the
    exact (AD) Jacobian of the trim scaled by the states' scales; and its dependence on the
    symbol is the line's compliance: the line pressure's row scales as 1/V."""
    p = lspump.load(SYSTEM)
    J, syms, eq_syms, x_eq, nominal = symbolic_jacobian(p, ["ls_line.volume"])
    V = syms["ls_line.volume"]
    op = lspump.trim(p)
    names = op.free_names
    S = np.array([model.state_scale(p)[model.state_names(p).index(n)] for n in names])
    Jn = op.free_jacobian() * S[None, :] / S[:, None]
    subs = {V: p.circuit.values()["ls_line.volume"], **{k: v for k, v in nominal.items()}}
    Jv = np.array(J.subs(subs).evalf(), dtype=float)
    assert np.allclose(Jv, Jn, rtol=1e-8, atol=1e-8 * np.abs(Jn).max())
    i = names.index("ls_line.p")
    row = [sp.simplify(e * V) for e in J.row(i)]  # V × the row: free of V
    assert all(V not in e.free_symbols for e in row)


def test_routh_conditions_in_a_component_key_agree_with_eigenvalues_on_a_grid():
    """Routh-Hurwitz in ls_line.volume on the cylinder system (its position a parameter, not a
    state): the closed-form verdict agrees with the reduced model's eigenvalues at every grid
    point, and the polynomial's roots are those eigenvalues."""
    from lspump.reduce.routh import routh_hurwitz

    p = lspump.load(SYSTEM)
    rh = routh_hurwitz(p, ["ls_line.volume"], 6)
    assert "cyl.x" not in rh.slow
    rh.run_check(n=3)
    c = rh.check
    assert c.agree >= 2 and c.agree + c.boundary == 3
    assert c.disagree == 0 and c.no_equilibrium == 0
