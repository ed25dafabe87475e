"""One self-supervised grasp trial, as the paper's robot ran them (section "Data Collection").

Trial i is a pure function of (seed, i, object set, config): its random numbers come from
``np.random.default_rng([seed, i])``, so the dataset is the same whatever the worker count.
Each trial yields three examples: ``grasp`` (state, random action, outcome), and the paper's
two augmentations, ``hold`` (the state after the regrasp, zero action) and ``release`` (the
state when the first grasp was released, the same action).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from regrasp.collect.cylinder import Cylinder, fitted_cylinder, initial_grasp_pose
from regrasp.collect.labels import tactile_contact
from regrasp.sim.config import SimConfig
from regrasp.sim.world import World


@dataclass(frozen=True)
class TrialConfig:
    """The protocol's ranges (the paper's: +-2 cm, +-17 degrees, 4-25 N)."""

    xy_perturbation_m: float = 0.01  # initial grasp: cylinder centre + U(-p, p) in x and y
    top_margin_m: float = 0.015  # initial z in [max(1 cm, h - finger length), h - margin]
    max_translation_m: float = 0.02
    max_rotation_deg: float = 17.0
    force_range_n: tuple[float, float] = (4.0, 25.0)
    placement_tries: int = 5  # redraw the object's pose when it rolls out of the workspace
    fallen_tilt_deg: float = 60.0  # after the trial, report objects tipped over this far


@dataclass(frozen=True)
class OnPolicyConfig:
    """Regrasps chosen by a learned model (the paper's second round of data): with
    probability ``exploration`` a trial's regrasp is the random one, otherwise the model's
    max_success choice."""

    checkpoint: str = ""
    checkpoint_sha256: str = ""  # a retrained model at the same path is another dataset
    exploration: float = 0.2
    threshold: float = 0.9

    def __post_init__(self) -> None:
        if not 0.0 <= self.exploration <= 1.0:
            raise ValueError(f"--exploration must be within [0, 1], got {self.exploration}")


@dataclass(frozen=True)
class CollectConfig:
    """Everything that determines a dataset; saved with it and checked on resume."""

    objects: str = "train"
    seed: int = 0
    trial: TrialConfig = field(default_factory=TrialConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    shard_trials: int = 25
    on_policy: OnPolicyConfig | None = None  # None: the paper's random regrasps

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        if self.on_policy is None:  # random-regrasp datasets read as before on-policy existed
            del d["on_policy"]
        return d


@dataclass
class TrialResult:
    """The examples of one trial (dicts of the dataset's fields) and what happened."""

    trial_id: int
    object_name: str
    examples: list[dict[str, Any]]
    success: bool
    fallen: bool
    cylinder: Cylinder | None


def gripper_frame_motion(dx: float, dy: float, dz: float, yaw: float) -> np.ndarray:
    """A world-frame motion expressed in the gripper frame of yaw ``yaw`` (m)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * dx + s * dy, -s * dx + c * dy, dz], dtype=np.float32)


def _place_object(world: World, name: str, rng: np.random.Generator, cfg: CollectConfig) -> None:
    lo, hi = cfg.sim.workspace.object_xy_range_m
    for _ in range(cfg.trial.placement_tries):
        world.reset(
            name, (rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi))
        )
        if world.object_in_workspace():
            return
    world.reset(name, (0.0, 0.0, 0.0))  # the robot puts it back in the middle


def _initial_grasp(rng: np.random.Generator, cfg: CollectConfig,
                   cyl: Cylinder | None) -> np.ndarray:  # fmt: skip
    """Pose of the first grasp (``initial_grasp_pose`` with this config), inside the workspace."""
    ws = cfg.sim.workspace
    pose = initial_grasp_pose(cyl, rng, cfg.sim.gripper.finger_length_m, ws.z_range_m[0],
                              cfg.trial.xy_perturbation_m, cfg.trial.top_margin_m)  # fmt: skip
    pose[0] = np.clip(pose[0], *ws.x_range_m)
    pose[1] = np.clip(pose[1], *ws.y_range_m)
    return pose


def sample_action(rng: np.random.Generator, cfg: CollectConfig,
                  commanded_pose: np.ndarray) -> tuple[np.ndarray, float]:  # fmt: skip
    """Random regrasp (dx, dy, dz [m], dyaw [rad]) and new force [N]; the motion starts from
    the commanded pose and is cut where it would leave the workspace (the table for z)."""
    t = cfg.trial
    m = t.max_translation_m
    turn = math.radians(rng.uniform(-t.max_rotation_deg, t.max_rotation_deg))
    motion = np.array([rng.uniform(-m, m), rng.uniform(-m, m), rng.uniform(-m, m), turn])
    motion = cfg.sim.workspace.clip_motion(commanded_pose, motion)
    force = rng.uniform(*t.force_range_n)
    return motion, force


def _state(obs: dict, force_before: float) -> dict[str, Any]:
    return {
        "rgb": obs["rgb"],
        "tactile_left": obs["tactile_left"],
        "tactile_right": obs["tactile_right"],
        "tactile_left_background": obs["tactile_left_background"],
        "tactile_right_background": obs["tactile_right_background"],
        "pose": obs["pose"].astype(np.float32),
        "force_before": np.float32(force_before),
    }


def _example(state: dict, kind: str, motion: np.ndarray, force_after: float, **meta) -> dict:
    pose = state["pose"]
    after = np.float32(force_after)  # the change is computed in the stored precision
    action = np.array([*motion, after - state["force_before"]], dtype=np.float32)
    return {
        **state,
        "action": action,
        "action_gripper_frame": gripper_frame_motion(*motion[:3], float(pose[3])),
        "force_after": after,
        "kind": kind,
        **meta,
    }


def run_trial(world: World, trial_id: int, cfg: CollectConfig, policy=None) -> TrialResult:
    """Steps 1-8 of the protocol (docs/dataset.md) for trial ``trial_id``. With ``policy``
    (a learned policy, for ``cfg.on_policy``) the regrasp is the policy's choice, except with
    probability ``cfg.on_policy.exploration``."""
    rng = np.random.default_rng([cfg.seed, trial_id])
    names = world.objects.names()
    name = names[int(rng.integers(len(names)))]
    _place_object(world, name, rng, cfg)
    cyl = fitted_cylinder(world.scene_point_cloud(), world.front_camera_pose()[0], rng)
    world.move_to(_initial_grasp(rng, cfg, cyl))
    force0 = rng.uniform(*cfg.trial.force_range_n)
    world.close(force0)  # records the pre-contact backgrounds first
    obs = world.observe()
    s_grasp = _state(obs, force0)
    motion, force1 = sample_action(rng, cfg, world.commanded_pose())
    if policy is not None and rng.random() >= cfg.on_policy.exploration:
        chosen = policy.act(obs, rng)
        motion = cfg.sim.workspace.clip_motion(world.commanded_pose(), chosen.motion)
        force1 = float(np.clip(chosen.force_n, *cfg.trial.force_range_n))
    world.open()
    s_release = _state(world.observe(), force0)
    world.move_relative(*motion)
    world.close(force1)
    s_hold = _state(world.observe(), force1)
    success = world.lift_and_hold()
    after = {s: world.tactile_image(s) for s in ("left", "right")}
    label_tactile = all(
        tactile_contact(after[s], world.tactile_background(s)) for s in ("left", "right")
    )
    fallen = world.object_tilt_rad() > math.radians(cfg.trial.fallen_tilt_deg)
    meta = {"label_sim": bool(success), "label_tactile": bool(label_tactile),
            "object_name": name, "trial_id": int(trial_id), "seed": int(cfg.seed)}  # fmt: skip
    examples = [
        _example(s_grasp, "grasp", motion, force1, **meta),
        _example(s_hold, "hold", np.zeros(4), force1, **meta),
        _example(s_release, "release", motion, force1, **meta),
    ]
    return TrialResult(trial_id, name, examples, bool(success), bool(fallen), cyl)
