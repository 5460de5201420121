"""Linearization (Ch. 3.4, App. B): state space and the App. B comparison table."""

import numpy as np

from lspump.solve import linearization as Lz


def test_linearize_statespace_and_appendix_b_table(op1):
    lin = Lz.linearize(op1.params, op1)
    ss = lin.to_statespace()
    assert ss.nstates == 8 and ss.ninputs == 2 and ss.noutputs == 10
    np.testing.assert_allclose(
        np.sort_complex(ss.poles()), np.sort_complex(op1.eigenvalues), rtol=1e-8
    )
    tab = Lz.jacobian_comparison(op1.params, op1)
    row = tab.set_index("entry")
    assert row.loc["df1/dx6", "rel_diff"] < 1e-3  # unchanged entries agree
    assert row.loc["df5/dx4", "rel_diff"] < 1e-3
    assert row.loc["df2/dx1", "rel_diff"] > 0.5  # x4o in place of the opening
    assert "K_SVA" in row.loc["df5/dx1", "reason"]
