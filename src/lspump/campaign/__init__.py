"""Design campaigns: many-parameter screens and tolerance studies, resumable, on Dask.

A campaign is a TOML spec (:mod:`lspump.campaign.spec`): a base parameter set, the keys that
vary (grid, Latin hypercube, Sobol', Halton, Saltelli) or their manufacturing tolerances
(Monte Carlo), and the analysis levels per design (``eig``, ``df``, ``sim``, ``orbit``).
:func:`run_campaign` evaluates the designs in chunks on Dask (a local cluster, or an existing
one), a process pool or this process, and writes each finished chunk to a Parquet store that a
later run resumes (:mod:`lspump.campaign.store`). :func:`load_campaign` reads a store back with
its analysis: the probability of hunting with a 95 % interval, stability maps and the
stable/hunting boundary, Sobol indices (SALib), confusion matrices of the predictions against
simulation::

    from lspump.campaign import load_spec, run_campaign, load_campaign
    run = run_campaign("examples/tolerance_scenario2.toml", "out/tol2")
    print(run.summary())
    res = load_campaign("out/tol2")
    res.frame                       # one row per design (pandas)
    res.summary_dict["ci95"]        # [low, high] of the fraction unstable
"""

from .analysis import (
    boundary,
    confusion_matrices,
    first_order_indices,
    sobol_indices,
    stability_map,
    summarize,
    wilson_interval,
)
from .engine import CampaignRun, run_campaign
from .engine import default_workers as default_workers  # (for benchmarks; not in __all__)
from .evaluate import evaluate_chunk as evaluate_chunk  # (for benchmarks; not in __all__)
from .result import CampaignResult, load_campaign
from .spec import CampaignSpec, Tolerance, VaryKey, load_spec, parse_spec
from .store import CampaignStore as CampaignStore  # (the store; users read it via load_campaign)

__all__ = [
    "CampaignSpec",
    "VaryKey",
    "Tolerance",
    "load_spec",
    "parse_spec",
    "run_campaign",
    "CampaignRun",
    "CampaignResult",
    "load_campaign",
    "summarize",
    "wilson_interval",
    "stability_map",
    "boundary",
    "sobol_indices",
    "first_order_indices",
    "confusion_matrices",
]
