"""One evaluation episode: place the object, let the policy regrasp until it lifts."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from regrasp.policy.base import Policy
from regrasp.sim.world import World


@dataclass(frozen=True)
class Episode:
    object_name: str
    success: bool
    regrasps: int  # closes after the first one
    force_n: float  # the force of the grasp that was lifted
    forced_lift: bool  # the regrasp limit made it lift
    # The executed regrasps: motion as clipped to the workspace (m, rad), force (N), the
    # policy's predicted success (None for the baselines), whether it lifted.
    actions: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


def run_episode(world: World, policy: Policy, object_name: str, rng: np.random.Generator,
                max_regrasps: int = 10) -> Episode:  # fmt: skip
    """Random object pose, the policy's start pose with open fingers, then its actions; at
    the regrasp limit the current grasp is lifted."""
    lo, hi = world.config.workspace.object_xy_range_m
    world.reset(object_name, (rng.uniform(lo, hi), rng.uniform(lo, hi),
                              rng.uniform(-math.pi, math.pi)))  # fmt: skip
    start = policy.start(world.scene_point_cloud(), world.front_camera_pose()[0], rng)
    ws = world.config.workspace
    start[0] = np.clip(start[0], *ws.x_range_m)
    start[1] = np.clip(start[1], *ws.y_range_m)
    start[2] = np.clip(start[2], *ws.z_range_m)
    world.move_to(start)
    closes = 0
    done: list[dict] = []
    while True:
        action = policy.act(world.observe(), rng)
        if action.keep_grasp and closes > 0:
            success = world.lift_and_hold()
            return Episode(object_name, success, closes - 1, world.force_command_n, False, done)
        world.open()
        motion = ws.clip_motion(world.commanded_pose(), action.motion)
        world.move_relative(*motion)
        force = float(np.clip(action.force_n, world.config.gripper.min_force_n,
                              world.config.gripper.max_force_n))  # fmt: skip
        world.close(force)
        closes += 1
        forced = not action.lift and closes > max_regrasps
        p = action.predicted_success
        done.append({"dx_m": float(motion[0]), "dy_m": float(motion[1]),
                     "dz_m": float(motion[2]), "dyaw_rad": float(motion[3]), "force_n": force,
                     "predicted_success": None if p is None else float(p),
                     "lift": bool(action.lift or forced)})  # fmt: skip
        if action.lift or forced:
            success = world.lift_and_hold()
            return Episode(object_name, success, closes - 1, force, forced, done)
