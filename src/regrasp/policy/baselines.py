"""The paper's baselines: the cylinder-fitting grasp, and random regrasps with a stability
classifier (the prior work's)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from regrasp import fields as F
from regrasp.plan.actions import ActionRanges
from regrasp.policy.base import Action
from regrasp.sim.config import CYLINDER_FORCE_N, LIFT_THRESHOLD, SimConfig
from regrasp.sim.cylinder import fitted_cylinder
from regrasp.sim.episode import NO_CYLINDER_POSE, first_grasp_pose, grasp_height_range_m


@dataclass
class CylinderPolicy:
    """Grasp the fitted cylinder's centroid with a constant 10 N and lift (paper)."""

    force_n: float = CYLINDER_FORCE_N
    name: str = "cylinder"
    sim: SimConfig = field(default_factory=SimConfig)

    def reset(self) -> None:
        """Nothing to forget: each episode is one fit and one grasp."""

    def start(self, scene_points, camera_pos, rng) -> np.ndarray:
        cyl = fitted_cylinder(scene_points, camera_pos, rng)
        if cyl is None:
            return np.array([*NO_CYLINDER_POSE, 0.0])
        z = float(np.clip(cyl.height_m / 2, *grasp_height_range_m(cyl.height_m, self.sim, False)))
        return np.array([cyl.centre_x_m, cyl.centre_y_m, z, rng.uniform(-math.pi / 2, math.pi / 2)])

    def act(self, observation, rng) -> Action:
        return Action(np.zeros(4), self.force_n, lift=True)


@dataclass
class RandomRegraspPolicy:
    """Random regrasps until a stability classifier (``stable(observation) -> p``, e.g. a
    tactile_vision_no_action model) says the current grasp holds; lifts at ``max_attempts``."""

    stable: object = None  # callable(observation) -> probability of the current grasp holding
    threshold: float = LIFT_THRESHOLD
    max_attempts: int = 50
    sim: SimConfig = field(default_factory=SimConfig)
    name: str = "random"
    _attempts: int = 0

    @property
    def ranges(self) -> ActionRanges:
        return self.sim.action_ranges()

    def reset(self) -> None:
        self._attempts = 0

    def start(self, scene_points, camera_pos, rng) -> np.ndarray:
        return first_grasp_pose(fitted_cylinder(scene_points, camera_pos, rng), rng, self.sim)

    def act(self, observation, rng) -> Action:
        force_now = float(observation[F.FORCE][0])
        in_contact = force_now > 0
        p = float(self.stable(observation)) if (in_contact and self.stable) else 0.0
        if in_contact and (p > self.threshold or self._attempts >= self.max_attempts):
            return Action(np.zeros(4), force_now, True, p, keep_grasp=True)
        self._attempts += 1
        a = rng.uniform(self.ranges.low, self.ranges.high)
        if not in_contact:  # first close: no motion, a random force
            a[:4] = 0.0
        return Action(a[:4], float(a[4]), lift=False, predicted_success=p)
