"""The policy interface: where to start (fingers open), then one action per observation."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from regrasp.collect.cylinder import Cylinder, CylinderFitError, fit_cylinder


@dataclass(frozen=True)
class Action:
    """A regrasp: open, move by ``motion`` (dx, dy, dz [m], dyaw [rad]), close with
    ``force_n``; then lift and hold when ``lift``. With ``keep_grasp`` the current grasp is
    lifted as it is (a stability classifier's "yes")."""

    motion: np.ndarray
    force_n: float
    lift: bool
    predicted_success: float | None = None
    keep_grasp: bool = False


class Policy(Protocol):
    name: str

    def start(self, scene_points: np.ndarray, camera_pos: np.ndarray,
              rng: np.random.Generator) -> np.ndarray:  # fmt: skip
        """The first pose (x, y, z, yaw) of the open gripper, from the front depth camera."""
        ...

    def act(self, observation: dict, rng: np.random.Generator) -> Action: ...


def fitted_cylinder(points: np.ndarray, camera_pos: np.ndarray,
                    rng: np.random.Generator) -> Cylinder | None:  # fmt: skip
    try:
        return fit_cylinder(points, rng, camera_pos)
    except CylinderFitError:
        return None


def collection_start_pose(cyl: Cylinder | None, rng: np.random.Generator,
                          finger_length_m: float = 0.075, z_min_m: float = 0.01,
                          perturbation_m: float = 0.01) -> np.ndarray:  # fmt: skip
    """The data-collection's initial grasp pose (random height and yaw around the cylinder),
    which the paper also used to start its learned policies."""
    cx, cy, h = (0.0, 0.0, 0.03) if cyl is None else (cyl.centre_x_m, cyl.centre_y_m,
                                                         cyl.height_m)  # fmt: skip
    lo = max(z_min_m, h - finger_length_m)
    hi = max(lo, h - 0.015)
    p = perturbation_m
    return np.array([cx + rng.uniform(-p, p), cy + rng.uniform(-p, p), rng.uniform(lo, hi),
                     rng.uniform(-math.pi / 2, math.pi / 2)])  # fmt: skip
