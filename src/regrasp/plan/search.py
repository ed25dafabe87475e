"""Searching the action space: the paper's stochastic search, and the cross-entropy method.

Both take ``score(candidates (N, 5)) -> calibrated probabilities``, (N,) for one model or
(K, N) for an ensemble's members, and return the chosen candidate, its (mean) probability,
the members' spread there and how many candidates were scored.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from regrasp.errors import ConfigError
from regrasp.plan.actions import ActionRanges, Bounds, paper_ranges, sample_candidates
from regrasp.plan.objectives import OBJECTIVES, choose, pessimistic_value
from regrasp.sim.config import LIFT_THRESHOLD, PAPER_FORCE_SWEEP, PAPER_RANDOM_CANDIDATES

ScoreFn = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Decision:
    action: np.ndarray  # dx, dy, dz (m), dyaw (rad), force (N)
    probability: float  # calibrated; an ensemble's: the members' mean
    evaluations: int
    spread: float = 0.0  # the ensemble members' standard deviation there (0: one model)


def _decision(members: np.ndarray, cands: np.ndarray, i: int, evaluations: int) -> Decision:
    m = np.atleast_2d(members)[:, i]
    return Decision(cands[i], float(m.mean()), evaluations, float(m.std()))


@dataclass(frozen=True)
class RandomSearch:
    """The paper: 4,900 uniform candidates + 100 zero-motion force sweeps, then an objective."""

    n_random: int = PAPER_RANDOM_CANDIDATES
    n_force_sweep: int = PAPER_FORCE_SWEEP
    ranges: ActionRanges = field(default_factory=paper_ranges)
    objective: str = "max_success"
    threshold: float = LIFT_THRESHOLD  # for min_force
    # for pessimistic and min_force: mean - kappa * std of an ensemble's members (one model:
    # no spread, no effect)
    kappa: float = 1.0

    def plan(
        self,
        score: ScoreFn,
        rng: np.random.Generator,
        current: np.ndarray | None = None,
        bounds: Bounds | None = None,
    ) -> Decision:
        """The objective's choice among fresh candidates (``current``: unused, the whole
        range is sampled as in the paper; ``bounds``: (low, high) inside it, where given)."""
        cands = sample_candidates(rng, self.n_random, self.n_force_sweep, self.ranges, bounds)
        p = score(cands)
        kwargs = {
            "min_force": {"threshold": self.threshold, "kappa": self.kappa},
            "pessimistic": {"kappa": self.kappa},
        }.get(self.objective, {})
        return _decision(p, cands, choose(self.objective, p, cands, **kwargs), len(cands))


@dataclass(frozen=True)
class CEMSearch:
    """Cross-entropy method: refit a Gaussian (clipped to the ranges) to the elite fraction of
    each population; maximises the success probability (``objective`` "pessimistic": mean -
    kappa * std of an ensemble's members). With ``trust_region`` > 0 the first Gaussian is
    centred on the current grasp (no motion, the current force) with that fraction of each
    range's half-width as its spread, so the search refines the grasp it has instead of
    jumping to the far corners of the range where a model extrapolates."""

    iterations: int = 4
    population: int = 500
    elite_fraction: float = 0.1
    ranges: ActionRanges = field(default_factory=paper_ranges)
    min_std_fraction: float = 0.02
    objective: str = "max_success"
    kappa: float = 1.0
    trust_region: float = 0.0

    def __post_init__(self) -> None:
        if self.objective not in ("max_success", "pessimistic"):
            raise ConfigError(
                "objective",
                f"of the CEM search must be max_success or "
                f"pessimistic (of {OBJECTIVES}), got {self.objective!r}",
            )
        if not 0.0 <= self.trust_region <= 1.0:
            raise ConfigError("trust_region", f"must be within [0, 1], got {self.trust_region}")

    def plan(
        self,
        score: ScoreFn,
        rng: np.random.Generator,
        current: np.ndarray | None = None,
        bounds: Bounds | None = None,
    ) -> Decision:
        """``current``: the no-change action (zero motion, the current force) the trust
        region starts from (the range's centre when not given); ``bounds``: (low, high)
        inside the ranges to search in, where given."""
        lo, hi = (self.ranges.low, self.ranges.high) if bounds is None else bounds
        width = self.ranges.high - self.ranges.low  # the spreads are fractions of the ranges
        mean, std = (lo + hi) / 2, (hi - lo) / 2
        if self.trust_region > 0:
            mean = np.clip(mean if current is None else np.asarray(current, float), lo, hi)
            std = self.trust_region * width / 2
        n_elite = max(1, int(round(self.elite_fraction * self.population)))
        best, best_value, evaluations = None, -np.inf, 0
        kappa = self.kappa if self.objective == "pessimistic" else 0.0
        for _ in range(self.iterations):
            cands = np.clip(rng.normal(mean, std, size=(self.population, 5)), lo, hi)
            members = np.atleast_2d(score(cands))
            value = pessimistic_value(members, kappa)
            evaluations += len(cands)
            order = np.argsort(value)[::-1]
            if value[order[0]] > best_value:
                best_value = float(value[order[0]])
                best = _decision(members, cands, int(order[0]), 0)
            elite = cands[order[:n_elite]]
            mean = elite.mean(axis=0)
            std = np.maximum(elite.std(axis=0), self.min_std_fraction * width)
        return Decision(best.action.copy(), best.probability, evaluations, best.spread)
