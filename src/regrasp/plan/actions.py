"""Candidate regrasp actions and the 13-number vectors the model reads.

A candidate is (dx, dy, dz [m, world frame], dyaw [rad], force [N, the new absolute force]),
inside ``regrasp.sim.config.ActionRanges`` (the paper's: +-2 cm, +-17 degrees, 4-25 N).
"""

from __future__ import annotations

import numpy as np

from regrasp.data.dataset import action_vectors
from regrasp.errors import ConfigError
from regrasp.sim.config import PAPER_FORCE_SWEEP, PAPER_RANDOM_CANDIDATES, ActionRanges

Bounds = tuple[np.ndarray, np.ndarray]  # (low, high) of the 5 action numbers

__all__ = [
    "Bounds",
    "ActionRanges",
    "action_vectors",
    "paper_ranges",
    "sample_candidates",
    "start_support_bounds",
]


def paper_ranges() -> ActionRanges:
    """The ranges of the default world (``SimConfig()``)."""
    return ActionRanges.from_config()


def sample_candidates(
    rng: np.random.Generator,
    n_random: int = PAPER_RANDOM_CANDIDATES,
    n_force_sweep: int = PAPER_FORCE_SWEEP,
    ranges: ActionRanges | None = None,
    bounds: Bounds | None = None,
) -> np.ndarray:
    """The paper's candidate set: ``n_random`` actions uniform in the ranges (in ``bounds``,
    (low, high) 5-vectors inside them, where given), plus ``n_force_sweep`` with zero motion
    sweeping the force range. (N, 5)."""
    if n_random < 0 or n_force_sweep < 0 or n_random + n_force_sweep == 0:
        raise ConfigError(
            "candidates",
            f"must be at least one, got n_random={n_random}, n_force_sweep={n_force_sweep}",
        )
    ranges = ranges or paper_ranges()
    low, high = (ranges.low, ranges.high) if bounds is None else bounds
    random = rng.uniform(low, high, size=(n_random, 5))
    sweep = np.zeros((n_force_sweep, 5))
    sweep[:, 4] = np.linspace(*ranges.force_range_n, n_force_sweep) if n_force_sweep else []
    return np.concatenate([random, sweep])


def start_support_bounds(ranges: ActionRanges, moved: np.ndarray) -> Bounds:
    """(low, high) of the candidates for a gripper that has ``moved`` (dx, dy, dz [m], dyaw
    [rad]) since the episode's start, such that the result stays within one regrasp's range
    of the start: where the training data's grasps are (the first grasp at the start, one
    regrasp from it), so where the model's success labels reach. Inside the ranges; the force
    range unchanged. A gripper already outside gets the motions that do not take it further
    out (zero included)."""
    offset = np.asarray(moved, dtype=float).copy()
    offset[3] = (offset[3] + np.pi) % (2 * np.pi) - np.pi
    low, high = ranges.low.copy(), ranges.high.copy()
    low[:4] = np.minimum(np.maximum(low[:4], low[:4] - offset), 0.0)
    high[:4] = np.maximum(np.minimum(high[:4], high[:4] - offset), 0.0)
    return low, high
