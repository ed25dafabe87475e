"""A hardware config checked whole, at load, before any command is sent (dry run or not):
every number finite and in its range, the camera's intrinsics and pose, the gripper's host,
port, speed, widths and timeout, the policy's threshold and regrasp limit, the workspace.
Each problem is one line naming the file and the key."""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

import numpy as np

from regrasp import fields as F
from regrasp.errors import RegraspError
from regrasp.fields import object_name_problem
from regrasp.hw.adapters import check_adapter_name
from regrasp.hw.wsg50 import SPEED_MM_S, STROKE_MM
from regrasp.sim.config import WorkspaceConfig

# A host name (RFC 1123 labels), an IPv4 address or an IPv6 address (hex and colons).
_HOST = re.compile(r"[A-Za-z0-9]([A-Za-z0-9.-]{0,252})|[0-9A-Fa-f:.]{2,45}")
MAX_TIMEOUT_S = 600.0  # a gripper command that takes longer has failed
MAX_CROP_PX = 4096  # more than any camera's frame
MAX_WORKSPACE_M = 2.0  # beyond any arm this drives (a Sawyer reaches 1.26 m)
MAX_POSE_M = 2.0


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, problem: str) -> RegraspError:
        return RegraspError(f"{self.source}: {key} {problem}")

    def number(self, key: str, v: Any, lo: float, hi: float, lo_open: bool = False) -> None:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.fail(key, f"must be a finite number, got {v!r}")
        if v < lo or v > hi or (lo_open and v == lo):
            raise self.fail(
                key, f"must be within {'(' if lo_open else '['}{lo:g}, {hi:g}], got {v:g}"
            )

    def numbers(self, key: str, values, lo: float, hi: float) -> None:
        for i, v in enumerate(values):
            self.number(f"{key}[{i}]", v, lo, hi)


def check_hardware_config(cfg, source: str) -> None:
    """Every field of ``cfg`` (``hw.config.HardwareConfig``) in range; RegraspError naming
    ``source`` and the key otherwise."""
    c = _Checker(source)
    if cfg.episodes < 1:
        raise c.fail("episodes", f"must be at least 1, got {cfg.episodes}")
    if cfg.seed < 0:
        raise c.fail("seed", f"must be at least 0, got {cfg.seed}")
    problem = object_name_problem(cfg.object_name)
    if problem is not None:
        raise c.fail(F.OBJECT_NAME, problem)
    if cfg.threshold is not None:
        c.number("threshold", cfg.threshold, 0.0, 1.0, lo_open=True)
        if cfg.threshold >= 1.0:
            raise c.fail("threshold", f"must be below 1, got {cfg.threshold:g}")
    if cfg.max_regrasps is not None and not 0 <= cfg.max_regrasps <= 1000:
        raise c.fail("max_regrasps", f"must be within [0, 1000], got {cfg.max_regrasps}")
    _check_gripper(c, cfg.gripper)
    for side in ("gelsight_left", "gelsight_right"):
        crop = getattr(cfg, side).crop_px
        if any(isinstance(v, bool) or not 0 <= v <= MAX_CROP_PX for v in crop):
            raise c.fail(f"{side}.crop_px", f"must be 4 pixel counts in [0, {MAX_CROP_PX}]")
    _check_camera(c, cfg.camera)
    _check_adapters(cfg)
    c.numbers("arm.start_pose", cfg.arm.start_pose, -MAX_POSE_M, MAX_POSE_M)
    if cfg.arm.view_pose is not None:
        c.numbers("arm.view_pose", cfg.arm.view_pose, -MAX_POSE_M, MAX_POSE_M)
    _check_workspace(c, cfg.workspace)


def _check_gripper(c: _Checker, g) -> None:
    if g.host is not None and (not isinstance(g.host, str) or not _HOST.fullmatch(g.host)):
        raise c.fail("gripper.host", f"must be a host name or an IP address, got {g.host!r}")
    if not 1 <= g.port <= 65535:
        raise c.fail("gripper.port", f"must be within [1, 65535], got {g.port}")
    c.number("gripper.speed_mm_s", g.speed_mm_s, *SPEED_MM_S)
    c.number("gripper.open_width_mm", g.open_width_mm, *STROKE_MM)
    c.number("gripper.part_width_mm", g.part_width_mm, *STROKE_MM)
    c.number("gripper.timeout_s", g.timeout_s, 0.0, MAX_TIMEOUT_S, lo_open=True)


def _check_camera(c: _Checker, cam) -> None:
    fx, fy, cx, cy = cam.intrinsics
    c.number("camera.intrinsics fx", fx, 0.0, 1e5, lo_open=True)
    c.number("camera.intrinsics fy", fy, 0.0, 1e5, lo_open=True)
    c.number("camera.intrinsics cx", cx, 0.0, 1e5)
    c.number("camera.intrinsics cy", cy, 0.0, 1e5)
    c.number("camera.depth_scale_m", cam.depth_scale_m, 0.0, 1.0, lo_open=True)
    m = cam.camera_to_table
    if len(m) != 4 or any(len(row) != 4 for row in m):
        raise c.fail("camera.camera_to_table", "must be a 4 x 4 matrix")
    for i, row in enumerate(m):
        c.numbers(f"camera.camera_to_table[{i}]", row, -1e3, 1e3)
    a = np.asarray(m, dtype=float)
    rot = a[:3, :3]
    if not np.allclose(a[3], [0, 0, 0, 1]) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-3):
        raise c.fail("camera.camera_to_table", "must be a rigid transform (rotation, translation)")
    if abs(np.linalg.det(rot) - 1.0) > 1e-3:
        raise c.fail("camera.camera_to_table", "must be a rotation, not a reflection")


def _check_adapters(cfg) -> None:
    """Every adapter a registered name (``hw.adapters``); nothing is imported or built."""
    named = [("arm.adapter", cfg.arm.adapter)]
    named += [
        (f"{side}.source.adapter", getattr(cfg, side).source.adapter)
        for side in ("gelsight_left", "gelsight_right")
    ]
    named += [(f"camera.{k}.adapter", getattr(cfg.camera, k).adapter) for k in ("color", "depth")]
    for key, name in named:
        if name is not None:
            check_adapter_name(name, key)


def _check_workspace(c: _Checker, workspace: dict) -> None:
    known = {f.name for f in dataclasses.fields(WorkspaceConfig)}
    for key, value in workspace.items():
        if key not in known:
            raise c.fail(f"workspace.{key}", f"is unknown (known: {', '.join(sorted(known))})")
        if isinstance(value, list | tuple):
            if len(value) != 2:
                raise c.fail(f"workspace.{key}", f"must be [low, high], got {value!r}")
            c.numbers(f"workspace.{key}", value, -MAX_WORKSPACE_M, MAX_WORKSPACE_M)
            if not value[0] < value[1]:
                raise c.fail(f"workspace.{key}", f"must have low < high, got {value!r}")
        else:
            c.number(f"workspace.{key}", value, 0.0, MAX_WORKSPACE_M)
