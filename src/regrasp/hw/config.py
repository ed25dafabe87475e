"""The real robot's settings, from one YAML file (docs/real_robot.md has an annotated one).

Every key is checked: an unknown key (a typo) or a value of the wrong type is refused in one
line naming it. Paths (the checkpoint, recorded frames) are relative to the YAML's folder.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from regrasp.errors import RegraspError
from regrasp.hw.checks import check_hardware_config
from regrasp.sim.yaml_text import load_unique_keys, read_utf8


@dataclass(frozen=True)
class GripperSettings:
    """The WSG-50 (``hw.wsg50``); without ``host`` only a dry run is possible."""

    host: str | None = None
    port: int = 1000
    speed_mm_s: float = 50.0
    open_width_mm: float = 110.0
    part_width_mm: float = 0.0  # the grasp command's nominal width (clamping travel covers)
    timeout_s: float = 10.0
    home: bool = True  # reference the fingers before the first episode


@dataclass(frozen=True)
class SourceSettings:
    """Where frames come from: a camera (``device``: index or path, through OpenCV; for
    depth, ``openni: true`` reads an OpenNI2 device), a ``recorded`` folder, or an
    ``adapter`` (``package.module:Class`` with read() and close(), built with ``options``)."""

    device: int | str | None = None
    recorded: str | None = None
    openni: bool = False
    adapter: str | None = None
    options: dict = field(default_factory=dict)


@dataclass(frozen=True)
class GelSightSettings:
    source: SourceSettings = field(default_factory=SourceSettings)
    crop_px: tuple[int, int, int, int] = (0, 0, 0, 0)  # top, bottom, left, right


@dataclass(frozen=True)
class CameraSettings:
    """The front RGB-D camera: intrinsics of the depth image in pixels, the pose of its
    optical frame (x right, y down, z forward) in the table frame."""

    color: SourceSettings = field(default_factory=SourceSettings)
    depth: SourceSettings = field(default_factory=SourceSettings)
    intrinsics: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # fx, fy, cx, cy
    camera_to_table: tuple[tuple[float, ...], ...] = ()  # 4 x 4
    depth_scale_m: float = 0.001  # metres per depth unit


@dataclass(frozen=True)
class ArmSettings:
    adapter: str | None = None  # package.module:Class implementing hw.robot.Arm
    options: dict = field(default_factory=dict)
    start_pose: tuple[float, float, float, float] = (0.0, 0.0, 0.30, 0.0)  # a dry run's
    # Where the arm leaves the front camera a clear view of the table (x, y, z [m], yaw
    # [rad]): a fresh look (the recommended recipe's unsure fallback) moves there first.
    view_pose: tuple[float, float, float, float] | None = None


@dataclass(frozen=True)
class HardwareConfig:
    checkpoint: str
    object_name: str = "object"
    episodes: int = 1
    recipe: str = "paper"  # the learned policy's (policy.config.RECIPES)
    max_regrasps: int | None = None  # None: the recipe's
    threshold: float | None = None  # None: the recipe's
    seed: int = 0
    gripper: GripperSettings = field(default_factory=GripperSettings)
    gelsight_left: GelSightSettings = field(default_factory=GelSightSettings)
    gelsight_right: GelSightSettings = field(default_factory=GelSightSettings)
    camera: CameraSettings = field(default_factory=CameraSettings)
    arm: ArmSettings = field(default_factory=ArmSettings)
    workspace: dict = field(default_factory=dict)  # overrides of the model's WorkspaceConfig

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _value(hint: Any, value: Any, where: str) -> Any:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, where)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        for arg in (a for a in args if a is not type(None)):
            try:
                return _value(arg, value, where)
            except RegraspError:
                continue
        raise RegraspError(f"{where}: {value!r} is not a {hint}")
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise RegraspError(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_value(args[0], v, where) for v in value)
        if len(value) != len(args):
            raise RegraspError(f"{where}: expected {len(args)} values, got {len(value)}")
        return tuple(_value(a, v, where) for a, v in zip(args, value, strict=True))
    if hint is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if hint in (int, str, bool, dict) and type(value) is hint:
        return value
    raise RegraspError(f"{where}: expected {getattr(hint, '__name__', hint)}, got {value!r}")


def _build(cls: type, data: Any, where: str) -> Any:
    if not isinstance(data, dict):
        raise RegraspError(f"{where}: expected a mapping, got {data!r}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise RegraspError(
            f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(names))})"
        )
    kwargs = {k: _value(hints[k], v, f"{where}.{k}") for k, v in data.items()}
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise RegraspError(f"{where}: {exc}") from exc


def load_hardware_config(path: str | Path) -> HardwareConfig:
    """The YAML file as a HardwareConfig, its paths made relative to the file's folder."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such hardware config")
    data = load_unique_keys(read_utf8(path), str(path))
    if not isinstance(data, dict) or "checkpoint" not in data:
        raise RegraspError(f"{path}: needs at least `checkpoint:` (the learned model)")
    cfg = _build(HardwareConfig, data, str(path))
    check_hardware_config(cfg, str(path))
    here = path.parent

    def rebased(src: SourceSettings) -> SourceSettings:
        rec = None if src.recorded is None else str(here / src.recorded)
        return dataclasses.replace(src, recorded=rec)

    cam = dataclasses.replace(
        cfg.camera, color=rebased(cfg.camera.color), depth=rebased(cfg.camera.depth)
    )
    gels = {
        side: dataclasses.replace(g, source=rebased(g.source))
        for side, g in (
            ("gelsight_left", cfg.gelsight_left),
            ("gelsight_right", cfg.gelsight_right),
        )
    }
    return dataclasses.replace(cfg, checkpoint=str(here / cfg.checkpoint), camera=cam, **gels)
