"""``routing="column"`` moves every entry of the saturated state's Jacobian column into B except
the state's own (kinematic) row, in both thesis circuits (the test-bed circuit's spool case once
lost df2/dx4 to a positional rule)."""

import numpy as np
import pytest

import lspump
from lspump.stability.loop import loop_transfer


@pytest.mark.parametrize("name", ["thesis", "table2"])
@pytest.mark.parametrize("case, state", [("spool", "x4"), ("actuator", "x6")])
def test_column_routing_moves_every_nonzero_entry_but_the_own_row(name, case, state):
    op = lspump.trim(lspump.load(name))
    names = op.free_names
    k = names.index(state)
    J = op.free_jacobian()
    G = loop_transfer(op, case, routing="column")
    expected = {names[i] for i in range(len(names)) if J[i, k] != 0 and i != k}
    assert set(G.routed) == expected
    assert ("x2" in expected) == (case == "spool")  # Eq. 9's df2/dx4 is in the spool column
    # what was routed left A and entered B; the rest of the column stays
    for i, n in enumerate(names):
        if n in expected:
            assert G.A[i, k] == 0.0 and G.B[i, 0] == J[i, k]
        else:
            assert G.A[i, k] == J[i, k] and G.B[i, 0] == 0.0
    assert np.count_nonzero(G.B) == len(expected)
