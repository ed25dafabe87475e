"""The policy interface: reset for a new episode, where to start (fingers open), then one action
per observation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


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

    def reset(self) -> None:
        """A new episode begins (the runners call it before ``start``)."""
        ...

    def start(
        self, scene_points: np.ndarray, camera_pos: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """The first pose (x, y, z, yaw) of the open gripper, from the front depth camera."""
        ...

    def act(self, observation: dict, rng: np.random.Generator) -> Action: ...
