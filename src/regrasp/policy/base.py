"""The policy interface: where to start (fingers open), then one action per observation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

# When a learned policy lifts (``policy.learned.LearnedPolicy.lift_rule``): the paper's
# calibrated-probability threshold, or also when no regrasp is predicted to beat keeping a
# closed grasp.
LIFT_RULES = ("threshold", "keep_unless_better")
# What a learned policy does when it has closed its regrasp budget's worth of times without
# being sure (``policy.learned.LearnedPolicy.unsure_fallback``): lift the grasp it has (the
# paper's), or grasp the fitted cylinder's centroid as the cylinder baseline does and lift.
UNSURE_FALLBACKS = ("lift", "cylinder")


@dataclass(frozen=True)
class Action:
    """A regrasp: open, move by ``motion`` (dx, dy, dz [m], dyaw [rad]), close with
    ``force_n``; then lift and hold when ``lift``. With ``keep_grasp`` the current grasp is
    lifted as it is (a stability classifier's "yes"). With ``to_pose`` (x, y, z [m], yaw
    [rad]) the gripper moves there instead, from where it was commanded to be
    (``motion_to``)."""

    motion: np.ndarray
    force_n: float
    lift: bool
    predicted_success: float | None = None
    keep_grasp: bool = False
    to_pose: np.ndarray | None = None

    def motion_to(self, commanded_pose: np.ndarray) -> np.ndarray:
        """The motion to execute from ``commanded_pose``: ``motion``, or the way to
        ``to_pose`` (the rotation the shorter way round)."""
        if self.to_pose is None:
            return np.asarray(self.motion, dtype=float)
        m = np.asarray(self.to_pose, dtype=float) - np.asarray(commanded_pose, dtype=float)
        m[3] = (m[3] + np.pi) % (2 * np.pi) - np.pi
        return m


class Policy(Protocol):
    name: str

    def start(self, scene_points: np.ndarray, camera_pos: np.ndarray,
              rng: np.random.Generator) -> np.ndarray:  # fmt: skip
        """The first pose (x, y, z, yaw) of the open gripper, from the front depth camera."""
        ...

    def act(self, observation: dict, rng: np.random.Generator) -> Action: ...
