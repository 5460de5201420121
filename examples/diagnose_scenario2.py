"""Why does the thesis's scenario 2 (control piston area x 0.34) hunt, and what fixes it?

python examples/diagnose_scenario2.py
"""

from lspump import analyze, load, loop_transfer, saturation_for, simulate, sweep, trim, verify

p = load("thesis-scenario2")
op = trim(p)
print(op.summary())

for case in ("actuator", "spool"):
    G = loop_transfer(op, case)
    result = analyze(G, saturation_for(G))
    print(result.summary())
    print(verify(result).to_frame().to_string(index=False))

sim = simulate(p, t_end=6.0)
print(sim.summary())

# what to change: actuator damping
res = sweep(p, {"K_AG": [1, 5, 10, 12, 15, 20, 40]}, cases=("spool",))
print(res.to_frame()[["K_AG", "stable", "max_real_eig", "spool_lc_hz"]].to_string(index=False))
