"""A campaign's results read back from its store, with everything the analysis tells."""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import LspumpError
from ..results import Result
from . import analysis
from .spec import CampaignSpec
from .store import CampaignStore

__all__ = ["CampaignResult", "load_campaign"]


@dataclass
class CampaignResult(Result):
    """The finished (or partly finished) designs of a store and their analysis.

    ``frame``: one row per design (:mod:`lspump.campaign.evaluate` lists the columns);
    :meth:`summary_dict` the numbers of :func:`~lspump.campaign.analysis.summarize`;
    :meth:`map` / :meth:`boundary` the projection on two keys; :meth:`sobol` and
    :meth:`first_order` the sensitivity indices; :meth:`confusion` the confusion matrices."""

    store: Path
    spec: CampaignSpec
    status: dict
    frame: Any = field(repr=False)

    # ------------------------------------------------------------------ analysis
    @cached_property
    def summary_dict(self) -> dict:
        return analysis.summarize(self.frame, self.spec)

    def map(self, x: str | None = None, y: str | None = None, bins: int | None = None) -> dict:
        """:func:`~lspump.campaign.analysis.stability_map` on keys ``x``, ``y`` (default
        the first two keys)."""
        x, y = self._pair(x, y)
        return analysis.stability_map(self.frame, self.spec, x, y, bins)

    def boundary(self, x: str | None = None, y: str | None = None) -> list[np.ndarray]:
        """The stable/hunting boundary projected on ``x``, ``y`` (polylines [SI])."""
        return analysis.boundary(self.map(x, y))

    def ranked_keys(self) -> list[str]:
        """The keys, most influential first where indices exist (total Sobol index, else
        RBD-FAST first-order index of ``max_real``), else in spec order."""
        keys = list(self.spec.keys)
        for block in (self.sobol or []) + (self.first_order or []):
            if block.get("output") == "max_real" and "error" not in block:
                score = dict(zip(block["keys"], block.get("ST", block["S1"])))
                return sorted(keys, key=lambda k: -score.get(k, 0.0))
        return keys

    def _pair(self, x, y):
        keys = self.spec.keys
        if len(keys) < 2 and (x is None or y is None):
            raise LspumpError(
                f"a map needs two keys; this campaign varies {', '.join(keys) or 'none'}"
            )
        return (x or keys[0], y or next(k for k in keys if k != (x or keys[0])))

    @cached_property
    def sobol(self) -> list[dict] | None:
        """Sobol indices (Saltelli design, complete campaign), else ``None``."""
        if self.spec.sampler != "saltelli" or len(self.frame) != self.spec.n_designs:
            return None
        return analysis.sobol_indices(self.frame, self.spec)

    @cached_property
    def first_order(self) -> list[dict] | None:
        """RBD-FAST first-order indices (random samplers other than Saltelli), else ``None``."""
        if self.spec.sampler in ("grid", "saltelli") or len(self.frame) < 40:
            return None
        return analysis.first_order_indices(self.frame, self.spec)

    @cached_property
    def confusion(self) -> list[dict]:
        return analysis.confusion_matrices(self.frame, self.spec)

    # ------------------------------------------------------------------ protocol
    def to_dict(self) -> dict:
        """The ``lspump campaign report --json`` contract."""
        maps = []
        keys = self.spec.keys
        for x, y in list(itertools.combinations(self.ranked_keys(), 2))[:6]:
            if len(self.frame) == 0:
                break
            lines = analysis.boundary(analysis.stability_map(self.frame, self.spec, x, y))
            maps.append({"x": x, "y": y, "boundary": [ln.tolist() for ln in lines]})
        return {
            "store": str(self.store),
            "spec_hash": self.spec.spec_hash,
            "name": self.spec.name,
            "sampler": self.spec.sampler,
            "keys": list(keys),
            "levels": self.status["levels"],
            "n_designs": self.spec.n_designs,
            "n_done": len(self.frame),
            "complete": self.status["complete"],
            "summary": self.summary_dict,
            "confusion": self.confusion,
            "sobol": self.sobol,
            "first_order": self.first_order,
            "maps": maps,
        }

    def summary(self) -> str:
        s = self.summary_dict
        lines = [
            f"campaign {self.spec.name or self.spec.spec_hash[:12]} ({self.spec.sampler}, "
            f"keys {', '.join(self.spec.keys)}): {s['n_done']} of {s['n_designs']} "
            "designs done"
        ]
        if s.get("fraction_unstable") is not None:
            lo, hi = s["ci95"]
            lines.append(
                f"  unstable (eigenvalues): {s['n_unstable']} of {s['n_analysed']} = "
                f"{100 * s['fraction_unstable']:.2f} % (95 % CI {100 * lo:.2f} .. "
                f"{100 * hi:.2f} %), {s['n_no_equilibrium']} without equilibrium"
            )
        for name, d in (s.get("df_limit_cycle") or {}).items():
            if d["fraction"] is not None:
                lines.append(
                    f"  DF limit cycle predicted ({name}): {d['count']} of {d['n']} = "
                    f"{100 * d['fraction']:.2f} %"
                )
        if s.get("sim_hunts") and s["sim_hunts"]["fraction"] is not None:
            d = s["sim_hunts"]
            lines.append(
                f"  simulation hunts: {d['count']} of {d['n']} = "
                f"{100 * d['fraction']:.2f} % (95 % CI {100 * d['ci95'][0]:.2f} .. "
                f"{100 * d['ci95'][1]:.2f} %)"
            )
        for c in self.confusion:
            lines.append(
                f"  {c['predictor']} vs {c['truth']}: tp {c['tp']} fp {c['fp']} "
                f"fn {c['fn']} tn {c['tn']}"
            )
        for block in (self.sobol or []) + (self.first_order or []):
            if "error" in block:
                lines.append(f"  indices of {block['output']}: {block['error']}")
                continue
            order = np.argsort(-np.asarray(block.get("ST", block["S1"])))
            parts = [
                f"{block['keys'][i]} S1 {block['S1'][i]:.2f}"
                + (f" ST {block['ST'][i]:.2f}" if "ST" in block else "")
                for i in order
            ]
            lines.append(f"  {block['method']} of {block['output']}: " + ", ".join(parts))
        return "\n".join(lines)

    def to_frame(self):
        return self.frame

    def plot(self) -> dict:
        """``{"map_<x>_<y>": ..., "margin": ..., "indices": ..., "inputs": ...}`` figures (the
        maps: pairs of the three most influential keys)."""
        from ..plotting import campaign as pc

        figs: dict[str, Any] = {}
        if len(self.frame) == 0:
            return figs
        for x, y in list(itertools.combinations(self.ranked_keys(), 2))[:3]:
            m = analysis.stability_map(self.frame, self.spec, x, y)
            figs[f"map_{x}_{y}"] = pc.plot_stability_map(m, analysis.boundary(m))
        valid = np.asarray(self.frame["valid"].fillna(False).astype(bool))
        figs["margin"] = pc.plot_margin_histogram(
            np.asarray(self.frame["max_real"], dtype=float)[valid],
            title=f"stability margin over {int(valid.sum())} designs",
        )
        figs["inputs"] = pc.plot_margin_vs_keys(
            {k: np.asarray(self.frame[k], dtype=float)[valid] for k in self.spec.keys},
            np.asarray(self.frame["max_real"], dtype=float)[valid],
            log={v.key: v.scale == "log" for v in self.spec.vary},
        )
        blocks = [b for b in (self.sobol or []) + (self.first_order or []) if "error" not in b]
        if blocks:
            figs["indices"] = pc.plot_indices(blocks)
        return figs


def load_campaign(store: str | os.PathLike) -> CampaignResult:
    """The results in a store (finished chunks) and their analysis."""
    st = CampaignStore.open(store)
    return CampaignResult(st.path, st.spec, st.status(), st.read())
