"""The learned policy on a real robot: the evaluation's episode (``episode.run_placed``) on a
``hw.robot.Robot`` built from a hardware YAML. ``dry_run`` replaces the gripper's TCP
connection with a printout of the commands it would send (the driver still encodes them) and
the arm with a printout of its motions; the sensors then read their recorded frames.

Each episode is appended to ``out/episodes.jsonl`` as it ends, so an interrupted run
keeps what it did and a run again into the folder adds to it; ``out/summary.json``
has the success rate of all its episodes (real ones, or dry ones for a dry run) with its
Wilson interval.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from regrasp import fields as F
from regrasp import fileio
from regrasp.collect.labels import tactile_contact
from regrasp.errors import ConfigError
from regrasp.evaluate.episode import run_placed
from regrasp.evaluate.table2 import wilson_interval
from regrasp.hw.adapters import load_adapter
from regrasp.hw.cameras import DepthCamera, GelSightReader, open_source
from regrasp.hw.config import HardwareConfig
from regrasp.hw.robot import DryRunArm, Robot
from regrasp.hw.wsg50 import WSG50, DryRunTransport
from regrasp.sim.config import SimConfig, WorkspaceConfig, config_from_dict

EPISODES_FILE, SUMMARY_FILE = "episodes.jsonl", "summary.json"


def robot_world(sim: SimConfig, cfg: HardwareConfig) -> SimConfig:
    """The policy's world with the real workspace (the YAML's ``workspace`` overrides, read
    as any config: ``sim.config.config_from_dict``, unknown keys refused)."""
    workspace = config_from_dict(WorkspaceConfig, {**asdict(sim.workspace), **cfg.workspace})
    return replace(sim, workspace=workspace)


def build_robot(
    cfg: HardwareConfig, sim: SimConfig, dry_run: bool, log: Callable[[str], None] = print
) -> Robot:
    """The robot of ``cfg``: its gripper, arm, GelSights and camera (module docstring)."""
    g = cfg.gripper
    if dry_run:
        gripper = WSG50(DryRunTransport(log), g.speed_mm_s)
        arm = DryRunArm(np.asarray(cfg.arm.start_pose, dtype=float), log)
    else:
        if g.host is None or cfg.arm.adapter is None:
            raise ConfigError(
                "gripper.host", "and arm.adapter are needed to run on hardware (or --dry-run)"
            )
        gripper = WSG50.connect(g.host, g.port, g.timeout_s, g.speed_mm_s)
        arm = load_adapter(cfg.arm.adapter, cfg.arm.options, "arm.adapter")
    tactile = (sim.gelsight_left.height_px, sim.gelsight_left.width_px)
    gelsights = {
        side: GelSightReader(open_source(s.source, dry_run), tactile, s.crop_px)
        for side, s in (("left", cfg.gelsight_left), ("right", cfg.gelsight_right))
    }
    cam = cfg.camera
    if len(cam.camera_to_table) != 4 or min(cam.intrinsics[:2]) <= 0:
        raise ConfigError(
            "camera", "needs intrinsics (fx, fy > 0, cx, cy) and a 4 x 4 camera_to_table"
        )
    camera = DepthCamera(
        open_source(cam.color, dry_run),
        open_source(cam.depth, dry_run),
        cam.intrinsics,
        np.asarray(cam.camera_to_table),
        (sim.camera.rgb_height_px, sim.camera.rgb_width_px),
        cam.depth_scale_m,
    )
    view = None if cfg.arm.view_pose is None else np.asarray(cfg.arm.view_pose, dtype=float)
    return Robot(
        sim,
        arm,
        gripper,
        gelsights,
        camera,
        cfg.object_name,
        g.open_width_mm,
        g.part_width_mm,
        touch=tactile_contact,
        sleep=(lambda s: None) if dry_run else time.sleep,
        log=log,
        view_pose=view,
    )


def _check_view_pose(pose, ws: WorkspaceConfig) -> None:
    """A view pose, where given, is finite and inside the workspace (the arm goes there)."""
    if pose is None:
        return
    out = ws.outside(pose)
    if out is not None:
        axis, v, (lo, hi) = out
        raise ConfigError(
            "arm.view_pose", f"{axis} = {v} m is outside the workspace [{lo}, {hi}] m"
        )
    if not np.isfinite(pose[3]):
        raise ConfigError("arm.view_pose", f"yaw must be finite, got {pose[3]}")


def hardware_policy(cfg: HardwareConfig, recipe_name: str | None = None):
    """The learned policy of ``cfg`` (its checkpoint; ``recipe_name`` or the YAML's recipe,
    with the YAML's threshold and max_regrasps over it) in the model's world with the real
    workspace, checked before anything moves."""
    from regrasp.model.checkpoint import load_checkpoint, sim_config_of
    from regrasp.policy.build import policy_from_checkpoint
    from regrasp.policy.config import recipe

    config = recipe(
        recipe_name or cfg.recipe, threshold=cfg.threshold, max_regrasps=cfg.max_regrasps
    )
    if config.unsure_fallback == "cylinder" and cfg.arm.view_pose is None:
        raise ConfigError(
            "arm.view_pose",
            "is needed by the unsure fallback's fresh look "
            "(where the arm leaves the camera a clear view of the table)",
        )
    ckpt = load_checkpoint(cfg.checkpoint)  # read (and its checksums checked) once
    sim = robot_world(sim_config_of(ckpt) or SimConfig(), cfg)
    _check_view_pose(cfg.arm.view_pose, sim.workspace)
    policy = policy_from_checkpoint(ckpt, config, sim=sim)
    if not policy.model.cfg.use_action:
        raise ConfigError(
            "checkpoint",
            "holds a no-action model; the policy chooses regrasps with an action-conditional one",
        )
    return policy


def run_hw(
    cfg: HardwareConfig,
    out: str | Path,
    dry_run: bool = False,
    episodes: int | None = None,
    confirm: Callable[[int], None] | None = None,
    log: Callable[[str], None] = print,
    policy=None,
) -> dict[str, Any]:
    """``episodes`` (default: the config's) of the learned ``policy`` (default:
    ``hardware_policy(cfg)``); ``confirm(i)`` runs before each (a real robot's operator
    places the object). Returns the summary."""
    out = Path(out)
    policy = policy or hardware_policy(cfg)
    robot = build_robot(cfg, policy.sim, dry_run, log)
    fileio.write_text(
        out / "hardware_config.json",
        json.dumps(
            {"dry_run": dry_run, **cfg.to_dict(), "policy_config": policy.config.to_dict()},
            indent=2,
        ),
    )
    rng = np.random.default_rng(cfg.seed)
    log_path = out / EPISODES_FILE  # a folder run again keeps its episodes and adds to them
    results = (
        [json.loads(line) for line in log_path.read_text().splitlines() if line.strip()]
        if log_path.is_file()
        else []
    )
    first = len(results)
    try:
        if cfg.gripper.home:
            robot.gripper.home()
        for i in range(first, first + (episodes or cfg.episodes)):
            if confirm is not None:
                confirm(i)
            robot.open()  # the simulated gripper starts each episode open
            episode = run_placed(robot, policy, rng, policy.config.max_regrasps).to_dict()
            results.append({"episode": i, "dry_run": dry_run, **episode})
            with open(log_path, "a") as fh:
                fh.write(json.dumps(results[-1]) + "\n")
            log(
                f"episode {i}: {'held' if episode['success'] else 'dropped'} after "
                f"{episode['regrasps']} regrasps, {episode['force_n']:.1f} N"
            )
    finally:
        robot.gripper.close()
    same = [r for r in results if r.get("dry_run") == dry_run]  # a dry run's are not counted
    k, n = sum(r["success"] for r in same), len(same)
    summary = {
        "episodes": n,
        "successes": k,
        "success_rate": k / n,
        "ci95": list(wilson_interval(k, n)),
        "dry_run": dry_run,
        F.OBJECT_NAME: cfg.object_name,
    }
    fileio.write_text(out / SUMMARY_FILE, json.dumps(summary, indent=2))
    return summary
