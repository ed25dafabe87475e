"""The paper's baselines: the cylinder-fitting grasp, and random regrasps with a stability
classifier (the prior work's)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from regrasp.collect.cylinder import fitted_cylinder, initial_grasp_pose
from regrasp.plan.actions import ActionRanges
from regrasp.policy.base import Action


@dataclass
class CylinderPolicy:
    """Grasp the fitted cylinder's centroid with a constant 10 N and lift (paper)."""

    force_n: float = 10.0
    name: str = "cylinder"

    def start(self, scene_points, camera_pos, rng) -> np.ndarray:
        cyl = fitted_cylinder(scene_points, camera_pos, rng)
        if cyl is None:
            return np.array([0.0, 0.0, 0.03, 0.0])
        z = float(np.clip(cyl.height_m / 2, 0.01, max(0.01, cyl.height_m - 0.015)))
        return np.array([cyl.centre_x_m, cyl.centre_y_m, z, rng.uniform(-math.pi / 2, math.pi / 2)])

    def act(self, observation, rng) -> Action:
        return Action(np.zeros(4), self.force_n, lift=True)


@dataclass
class RandomRegraspPolicy:
    """Random regrasps until a stability classifier (``stable(observation) -> p``, e.g. a
    tactile_vision_no_action model) says the current grasp holds; lifts at ``max_attempts``."""

    stable: object = None  # callable(observation) -> probability of the current grasp holding
    threshold: float = 0.9
    max_attempts: int = 50
    ranges: ActionRanges = field(default_factory=ActionRanges)
    name: str = "random"
    _attempts: int = 0

    def start(self, scene_points, camera_pos, rng) -> np.ndarray:
        self._attempts = 0
        return initial_grasp_pose(fitted_cylinder(scene_points, camera_pos, rng), rng)

    def act(self, observation, rng) -> Action:
        in_contact = observation["force"][0] > 0
        p = float(self.stable(observation)) if (in_contact and self.stable) else 0.0
        if in_contact and (p > self.threshold or self._attempts >= self.max_attempts):
            return Action(np.zeros(4), float(observation["force"][0]), True, p, keep_grasp=True)
        self._attempts += 1
        a = rng.uniform(self.ranges.low, self.ranges.high)
        if not in_contact:  # first close: no motion, a random force
            a[:4] = 0.0
        return Action(a[:4], float(a[4]), lift=False, predicted_success=p)
