"""Candidate regrasp actions and the 12-number vectors the model reads.

A candidate is (dx, dy, dz [m, world frame], dyaw [rad], force [N, the new absolute force]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ActionRanges:
    """The paper's: translation [-2, +2] cm per axis, rotation [-17, +17] deg, force 4-25 N."""

    max_translation_m: float = 0.02
    max_rotation_deg: float = 17.0
    force_range_n: tuple[float, float] = (4.0, 25.0)

    @property
    def low(self) -> np.ndarray:
        m, r = self.max_translation_m, math.radians(self.max_rotation_deg)
        return np.array([-m, -m, -m, -r, self.force_range_n[0]])

    @property
    def high(self) -> np.ndarray:
        m, r = self.max_translation_m, math.radians(self.max_rotation_deg)
        return np.array([m, m, m, r, self.force_range_n[1]])


def sample_candidates(rng: np.random.Generator, n_random: int = 4900, n_force_sweep: int = 100,
                      ranges: ActionRanges = ActionRanges()) -> np.ndarray:  # fmt: skip
    """The paper's candidate set: ``n_random`` actions uniform in the ranges, plus
    ``n_force_sweep`` with zero motion sweeping the force range. (N, 5)."""
    if n_random < 0 or n_force_sweep < 0 or n_random + n_force_sweep == 0:
        raise ValueError(f"need candidates: n_random={n_random}, n_force_sweep={n_force_sweep}")
    random = rng.uniform(ranges.low, ranges.high, size=(n_random, 5))
    sweep = np.zeros((n_force_sweep, 5))
    sweep[:, 4] = np.linspace(*ranges.force_range_n, n_force_sweep) if n_force_sweep else []
    return np.concatenate([random, sweep])


def action_vectors(candidates: np.ndarray, pose: np.ndarray, force_now_n: float) -> np.ndarray:
    """(N, 12): motion and rotation, force change, the state's pose, motion in the gripper
    frame (the layout of regrasp.data.dataset.action_vector)."""
    c = np.asarray(candidates, dtype=np.float64)
    n = len(c)
    yaw = float(pose[3])
    cos, sin = math.cos(yaw), math.sin(yaw)
    frame = np.stack([cos * c[:, 0] + sin * c[:, 1], -sin * c[:, 0] + cos * c[:, 1], c[:, 2]], 1)
    poses = np.broadcast_to(np.asarray(pose, float), (n, 4))
    out = np.concatenate([c[:, :4], (c[:, 4] - force_now_n)[:, None], poses, frame], axis=1)
    return out.astype(np.float32)
