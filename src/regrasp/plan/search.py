"""Searching the action space: the paper's stochastic search, and the cross-entropy method.

Both take ``score(candidates (N, 5)) -> calibrated probabilities (N,)`` and return the chosen
candidate, its probability and how many candidates were scored.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from regrasp.plan.actions import ActionRanges, paper_ranges, sample_candidates
from regrasp.plan.objectives import choose

ScoreFn = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Decision:
    action: np.ndarray  # dx, dy, dz (m), dyaw (rad), force (N)
    probability: float
    evaluations: int


@dataclass(frozen=True)
class RandomSearch:
    """The paper: 4,900 uniform candidates + 100 zero-motion force sweeps, then an objective."""

    n_random: int = 4900
    n_force_sweep: int = 100
    ranges: ActionRanges = field(default_factory=paper_ranges)
    objective: str = "max_success"
    threshold: float = 0.9  # for min_force

    def plan(self, score: ScoreFn, rng: np.random.Generator) -> Decision:
        cands = sample_candidates(rng, self.n_random, self.n_force_sweep, self.ranges)
        p = score(cands)
        kwargs = {"threshold": self.threshold} if self.objective == "min_force" else {}
        i = choose(self.objective, p, cands, **kwargs)
        return Decision(cands[i], float(p[i]), len(cands))


@dataclass(frozen=True)
class CEMSearch:
    """Cross-entropy method: refit a Gaussian (clipped to the ranges) to the elite fraction of
    each population; maximises the success probability."""

    iterations: int = 4
    population: int = 500
    elite_fraction: float = 0.1
    ranges: ActionRanges = field(default_factory=paper_ranges)
    min_std_fraction: float = 0.02

    def plan(self, score: ScoreFn, rng: np.random.Generator) -> Decision:
        lo, hi = self.ranges.low, self.ranges.high
        mean, std = (lo + hi) / 2, (hi - lo) / 2
        n_elite = max(1, int(round(self.elite_fraction * self.population)))
        best, best_p, evaluations = mean.copy(), -1.0, 0
        for _ in range(self.iterations):
            cands = np.clip(rng.normal(mean, std, size=(self.population, 5)), lo, hi)
            p = score(cands)
            evaluations += len(cands)
            order = np.argsort(p)[::-1]
            if p[order[0]] > best_p:
                best, best_p = cands[order[0]].copy(), float(p[order[0]])
            elite = cands[order[:n_elite]]
            mean = elite.mean(axis=0)
            std = np.maximum(elite.std(axis=0), self.min_std_fraction * (hi - lo))
        return Decision(best, best_p, evaluations)
