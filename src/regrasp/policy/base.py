"""The policy interface: where to start (fingers open), then one action per observation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

# When a learned policy lifts (``policy.learned.LearnedPolicy.lift_rule``): the paper's
# calibrated-probability threshold, or also when no regrasp is predicted to beat keeping a
# closed grasp.
LIFT_RULES = ("threshold", "keep_unless_better")
# What a learned policy does when it has closed its regrasp limit's worth of times without
# being sure (``policy.learned.LearnedPolicy.unsure_fallback``): lift the grasp it has (the
# paper's), or look again and grasp as the cylinder baseline does.
UNSURE_FALLBACKS = ("lift", "cylinder")


@dataclass(frozen=True)
class Action:
    """A regrasp: open, move by ``motion`` (dx, dy, dz [m], dyaw [rad]), close with
    ``force_n``; then lift and hold when ``lift``. With ``keep_grasp`` the current grasp is
    lifted as it is (a stability classifier's "yes"). With ``refit`` the gripper opens and the
    policy starts again from a fresh look: the runner calls its ``start`` with a new depth
    image (taken as if the arm had moved out of view) and approaches that pose (no close)."""

    motion: np.ndarray
    force_n: float
    lift: bool
    predicted_success: float | None = None
    keep_grasp: bool = False
    refit: bool = False


class Policy(Protocol):
    name: str

    def start(self, scene_points: np.ndarray, camera_pos: np.ndarray,
              rng: np.random.Generator) -> np.ndarray:  # fmt: skip
        """The first pose (x, y, z, yaw) of the open gripper, from the front depth camera."""
        ...

    def act(self, observation: dict, rng: np.random.Generator) -> Action: ...
