"""Run the two example campaigns and print what they tell (about 2 minutes on 2 cores):

    python examples/run_campaigns.py [OUT]        # stores and HTML reports in OUT (./out)

* examples/tolerance_scenario2.toml: Monte Carlo over production tolerances around scenario 2
  with K_AG = 14 N s/m: the probability of hunting with its 95 % interval, and the DF and
  eigenvalue verdicts against simulation;
* examples/sobol_screen.toml: Sobol indices of the stability margin and of the hunting
  amplitude over 4 keys (a Saltelli design);
* the exact sensitivity ranking of the critical mode for thesis and thesis-scenario2.

A re-run reuses the stores (nothing is recomputed); delete OUT to start again.
"""

import sys
from pathlib import Path

from lspump import load_set
from lspump.campaign import load_campaign, run_campaign
from lspump.report.campaign import write_campaign_report
from lspump.stability.sensitivity import eigen_sensitivity


def main(out: Path) -> None:
    here = Path(__file__).parent
    out.mkdir(exist_ok=True)
    for name in ("tolerance_scenario2", "sobol_screen"):
        run = run_campaign(here / f"{name}.toml", out / name)
        print(run.summary())
        res = load_campaign(out / name)
        print(res.summary())
        write_campaign_report(res, out / f"{name}.html")
        print(f"wrote {out / name}.html\n")
    for set_name in ("thesis", "thesis-scenario2"):
        s = eigen_sensitivity(load_set(set_name))
        print(s.summary().splitlines()[0])
        for r in s.ranking()[:6]:
            print(
                f"  {r['key']:20s} {r['d_max_real_d_log_p']:+9.3f} rad/s  "
                f"{r['d_frequency_hz_d_log_p']:+8.3f} Hz  per unit relative change"
            )


if __name__ == "__main__":  # the campaign's worker processes import this file: guard it
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out"))
