"""One evaluation episode: place the object, let the policy regrasp until it lifts.

Placement and each regrasp are ``regrasp.sim.episode``'s, the same the Gymnasium env steps
and the data collection runs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from regrasp.errors import RegraspError
from regrasp.policy.base import Policy
from regrasp.sim.config import MAX_REGRASPS
from regrasp.sim.episode import approach, place_object, regrasp
from regrasp.sim.privileged import observe
from regrasp.sim.world import World

MAX_REFITS = 1  # fresh starts a policy may ask for in one episode


@dataclass(frozen=True)
class Episode:
    object_name: str
    success: bool
    regrasps: int  # closes after the first one
    force_n: float  # the force of the grasp that was lifted
    forced_lift: bool  # the regrasp limit made it lift
    # The executed regrasps: motion as clipped to the workspace (m, rad), force (N), the
    # policy's predicted success (None for the baselines and a learned policy's unsure
    # fallback, which grasps as the cylinder baseline), whether it lifted.
    actions: list[dict] = field(default_factory=list)
    refits: int = 0  # times the policy started again from a fresh look (Action.refit)

    def to_dict(self) -> dict:
        return asdict(self)


def _executed(motion: np.ndarray, force_n: float, predicted: float | None, lift: bool) -> dict:
    return {
        "dx_m": float(motion[0]),
        "dy_m": float(motion[1]),
        "dz_m": float(motion[2]),
        "dyaw_rad": float(motion[3]),
        "force_n": force_n,
        "predicted_success": None if predicted is None else float(predicted),
        "lift": bool(lift),
    }


def run_episode(
    world: World,
    policy: Policy,
    object_name: str,
    rng: np.random.Generator,
    max_regrasps: int = MAX_REGRASPS,
) -> Episode:
    """Random object pose, the policy's start pose with open fingers, then its actions; at
    the regrasp limit the current grasp is lifted."""
    place_object(world, object_name, rng)
    return run_placed(world, policy, rng, max_regrasps)


def run_placed(
    world: World, policy: Policy, rng: np.random.Generator, max_regrasps: int = MAX_REGRASPS
) -> Episode:
    """``run_episode`` from the object as it is now placed (the oracle replays placements). A
    policy may start again from a fresh look (``Action.refit``) once per episode."""
    object_name = world.object.name
    policy.reset()
    approach(world, policy.start(world.scene_point_cloud(), world.believed_camera_pose()[0], rng))
    closes = refits = 0
    done: list[dict] = []
    while True:
        action = policy.act(observe(world, getattr(policy, "reads_world_state", False)), rng)
        if action.refit:
            if refits >= MAX_REFITS:
                raise RegraspError(
                    f"policy {policy.name!r} asked to start again more than "
                    f"{MAX_REFITS} time(s) in one episode"
                )
            refits += 1
            world.open()
            approach(
                world, policy.start(world.scene_point_cloud(), world.believed_camera_pose()[0], rng)
            )
            continue
        if action.keep_grasp and closes > 0:
            success = world.lift_and_hold()
            return Episode(
                object_name, success, closes - 1, world.force_command_n, False, done, refits
            )
        closes += 1
        forced = not action.lift and closes > max_regrasps
        step = regrasp(world, action.motion, action.force_n, lift=action.lift or forced)
        done.append(
            _executed(step.motion, step.force_n, action.predicted_success, action.lift or forced)
        )
        if step.success is not None:
            return Episode(
                object_name, bool(step.success), closes - 1, step.force_n, forced, done, refits
            )
