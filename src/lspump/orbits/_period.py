"""Per-state statistics over one period, shared by the orbit results (shooting, harmonic
balance): subclasses provide ``state_names`` and ``x`` (one period on a uniform grid, the last
row equal to the first)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np


class PeriodStats:
    """``minimum``, ``maximum``, ``amplitude`` (peak-to-peak) and ``mean`` of each state [SI]."""

    if TYPE_CHECKING:  # what a subclass provides (a dataclass field or a property)

        @property
        def x(self) -> np.ndarray: ...

        @property
        def state_names(self) -> tuple[str, ...]: ...

    def _per_state(self, fn) -> dict[str, float]:
        x = self.x[:-1]
        return {n: float(fn(x[:, i])) for i, n in enumerate(self.state_names)}

    @property
    def minimum(self) -> dict[str, float]:
        return self._per_state(np.min)

    @property
    def maximum(self) -> dict[str, float]:
        return self._per_state(np.max)

    @property
    def amplitude(self) -> dict[str, float]:
        """Peak-to-peak of each state over the period [SI]."""
        return self._per_state(np.ptp)

    @property
    def mean(self) -> dict[str, float]:
        return self._per_state(np.mean)
