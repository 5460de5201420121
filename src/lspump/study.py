"""The three scenarios of Ch. 6 as one chain: operating point, eigenvalues, G(s) for both
saturation cases, N(A), intersections, verdicts, filtering, verification by simulation, and
a comparison with what the thesis reports. :func:`run_study` returns a :class:`Study`;
:func:`lspump.report.write_report` turns it into one self-contained HTML file."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .describing import DescribingFunctionAnalysis, analyze, saturation_for
from .errors import LspumpError
from .loop import loop_transfer
from .operating_point import OperatingPoint, trim
from .parameters import load_set
from .simulate import SimulationResult, simulate
from .verification import LinearComparison, Verification, compare_linear_nonlinear, verify

SCENARIOS = {"scenario1": "thesis", "scenario2": "thesis-scenario2",
             "scenario3": "thesis-scenario3"}

# What Ch. 6 reports, per scenario and case (for the comparison table).
THESIS = {
    "scenario1": {
        "actuator": "no intersection: no limit cycle (Fig. 42), correct",
        "spool": "one intersection: a false limit-cycle prediction (Fig. 43); blamed on the "
                 "filtering hypothesis (two resonant peaks near the low-frequency gain, Fig. 54)",
        "simulation": "stable (Figs. 16-20, 34-37)",
    },
    "scenario2": {
        "actuator": "one intersection, stable limit cycle near 278 rad/s (44 Hz), 19 mm (Fig. 44)",
        "spool": "not reported",
        "simulation": "NL simulation: a 40-50 Hz component and a saturated ~20 Hz one (Fig. 46); "
                      "loop simulation close to 44 Hz (Fig. 45)",
    },
    "scenario3": {
        "actuator": "one intersection, stable limit cycle near 17.1 rad/s (3 Hz), 80 mm (Fig. 47)",
        "spool": "no intersection (Fig. 50); the loop simulation is unstable (Fig. 52)",
        "simulation": "NL simulation 3-4 Hz with the actuator hitting both stops (Fig. 48)",
    },
}


@dataclass
class CaseResult:
    """One saturation case of a study: the analysis and its verification, or why not."""

    case: str
    analysis: DescribingFunctionAnalysis | None
    verification: Verification | None
    reason: str | None = None

    def to_json(self) -> dict:
        d = {"case": self.case, "analysis": self.analysis.to_json() if self.analysis else None,
             "verification": self.verification.to_json() if self.verification else None}
        if self.reason:
            d["reason"] = self.reason
        return d


@dataclass
class Study:
    scenario: str
    parameter_set: str
    op: OperatingPoint
    cases: list[CaseResult]
    simulation: SimulationResult
    linear_check: LinearComparison | None = None
    thesis: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        sim = self.simulation.metrics(["x1", "x4", "x6"])
        return {"scenario": self.scenario, "parameter_set": self.parameter_set,
                "operating_point": self.op.to_json(self.parameter_set),
                "cases": [c.to_json() for c in self.cases],
                "simulation_from_rest": {"t_end": float(self.simulation.t[-1]), "signals": sim},
                "linear_vs_nonlinear": self.linear_check.rows() if self.linear_check else None,
                "thesis": self.thesis}

    def summary(self) -> str:
        lines = [f"{self.scenario} ({self.parameter_set}): operating point {self.op.branch} "
                 f"branch, {'stable' if self.op.stable else 'unstable'}"]
        for c in self.cases:
            lines.append(f"[{c.case}] thesis: {self.thesis.get(c.case, '')}")
            if c.analysis is None:
                lines.append(f"  not analysed: {c.reason}")
                continue
            lines.append("  " + c.analysis.summary().replace("\n", "\n  "))
            if c.verification is not None:
                for r in c.verification.rows():
                    mh = r["measured_hz"]
                    lines.append(f"  {r['simulation']}: measured "
                                 f"{'-' if mh is None else f'{mh:.4g} Hz'}, amplitude "
                                 f"{r['measured_amplitude']:.3g}: {r['verdict']}")
        m = self.simulation.metrics(["x6"])["x6"]
        f = m["dominant_frequency_hz"]
        lines.append(f"NL simulation from rest: x6 p2p {m['peak_to_peak']:.4g} m, dominant "
                     f"{'-' if f is None else f'{f:.4g} Hz'}; thesis: "
                     f"{self.thesis.get('simulation', '')}")
        return "\n".join(lines)


def run_study(scenario: str, *, overrides=None, t_end: float = 6.0, jacobian: str = "exact",
              progress: Callable[[float, str], None] | None = None) -> Study:
    """Run the whole chain for ``scenario`` (``scenario1``..``3`` or any parameter set name).

    ``jacobian="appendix-b"`` breaks the loops of the App. B partials as printed instead of the
    exact Jacobian (to compare with the thesis's Eq. 30; the verification still simulates the
    exact model)."""
    name = SCENARIOS.get(scenario, scenario)
    ps = load_set(name, overrides)

    def step(f, what):
        if progress:
            progress(f, what)

    step(0.0, "operating point")
    op = trim(ps.params)
    if jacobian not in ("exact", "appendix-b"):
        raise LspumpError(f"jacobian must be 'exact' or 'appendix-b', got {jacobian!r}")
    A = None
    if jacobian == "appendix-b":
        from .linearize import appendix_b_jacobian

        A = appendix_b_jacobian(ps.params, op)
    cases = []
    for i, case in enumerate(("actuator", "spool")):
        step(0.1 + 0.3 * i, f"{case} case: G(s), describing function")
        G = loop_transfer(op, case, A=A)
        try:
            nl = saturation_for(G)
        except LspumpError as e:
            cases.append(CaseResult(case, None, None, str(e)))
            continue
        a = analyze(G, nl)
        step(0.2 + 0.3 * i, f"{case} case: verification by simulation")
        cases.append(CaseResult(case, a, verify(a)))
    step(0.6, "linear against nonlinear (Ch. 4.2)")
    lin = compare_linear_nonlinear(op, t_end=1.0)
    step(0.7, "nonlinear simulation from rest")
    sim = simulate(ps.params, t_end=t_end, parameter_set=ps.name)
    step(1.0, "done")
    return Study(scenario, ps.name, op, cases, sim, lin, THESIS.get(scenario, {}))
