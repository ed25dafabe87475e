"""Typed, frozen configuration of the simulated world. Units are in the field names."""

from __future__ import annotations

import math
import typing
from dataclasses import asdict, dataclass, field, fields, is_dataclass, replace

import numpy as np

from regrasp.errors import ConfigError

# Taxim's GelSight calibration: 640x480 pixels at 0.0295 mm/pixel. Keeping this field of view
# keeps the optics calibrated; lower resolutions resample the same 18.88 x 14.16 mm area.
TAXIM_FOV_W_MM = 640 * 0.0295
TAXIM_FOV_H_MM = 480 * 0.0295
CALIBRATIONS = ("gelsight", "gelsight_mini")

# The grasp protocol's numbers, one home each (the paper, section IV): the policies, the
# planner, the collection, the evaluation, the hardware config and the CLI read them here.
LIFT_THRESHOLD = 0.9  # lift when the calibrated predicted success is above this (paper)
MAX_REGRASPS = 10  # regrasps after the first close, then the grasp is lifted as it is
MAX_REGRASPS_LIMIT = 100  # the most a policy may be given: ten times the paper's
CYLINDER_FORCE_N = 10.0  # the cylinder baseline's constant grasp force (paper)
LIFT_HEIGHT_M = 0.10  # lift this far, then hold
HOLD_S = 4.0  # paper: lift and wait in the air for 4 s


@dataclass(frozen=True)
class GripperConfig:
    """A WSG-50-class parallel gripper on a floating, gravity-compensated x/y/z/yaw base."""

    max_opening_m: float = 0.110
    min_force_n: float = 4.0
    max_force_n: float = 25.0
    close_speed_m_s: float = 0.04  # per finger; WSG-50 grasps at up to 420 mm/s, slower is gentler
    open_speed_m_s: float = 0.08
    max_speed_m_s: float = 0.42  # WSG-50 finger speed limit (5-420 mm/s)
    max_accel_m_s2: float = 5.0  # WSG-50 finger acceleration limit (0.1-5 m/s^2)
    finger_length_m: float = 0.075  # pad centre to palm
    pad_half_w_m: float = 0.012  # sensor area 24 x 18 mm (paper), horizontal
    pad_half_h_m: float = 0.009  # vertical
    move_speed_m_s: float = 0.10
    turn_speed_rad_s: float = 1.0
    # Elastomer friction grows with the real contact area: a pad's friction coefficient is
    # mu * (1 - w + w * sqrt(fraction of the imaged gel in contact)), so a pad that touches
    # the object only along an edge holds less than one that is fully covered.
    gel_area_friction_weight: float = 0.6
    # The open gripper waits at this pad-centre height and approaches a grasp from it, as a
    # pick from above: across at this height with the yaw set, then straight down. Above the
    # tallest built-in object (22 cm) with the pads (9 mm below the centre) clear of it.
    home_z_m: float = 0.30
    lift_height_m: float = LIFT_HEIGHT_M
    # The lift runs as the Sawyer's Cartesian planner moves by default (Intera SDK motion
    # waypoint options: 0.6 m/s, 0.6 m/s^2 linear): a trapezoidal velocity profile, so the
    # grasp also carries the lift's acceleration (about 6% of g), with a step in it.
    lift_speed_m_s: float = 0.6
    lift_accel_m_s2: float = 0.6
    hold_s: float = HOLD_S

    def drive_inertia_kg(self) -> float:
        """The finger drive's inertia as the finger feels it (kg, MuJoCo armature): the mass
        its largest force accelerates at the WSG-50's acceleration limit, 25 / 5 = 5 kg. (A
        motor's rotor through its belt weighs on the finger; the WSG-50's rotor and pulley are
        unpublished, its acceleration limit is.)"""
        return self.max_force_n / self.max_accel_m_s2


@dataclass(frozen=True)
class GelSightConfig:
    """One GelSight: depth from behind the gel -> height map (mm) -> Taxim image."""

    height_px: int = 120
    width_px: int = 160
    calibration: str = "gelsight"
    shadows: bool = False
    # Gel as a bed of springs (Winkler foundation): the press depth d is the one at which
    # stiffness * sum(max(0, d - gap)) * pixel area equals the measured normal force. 0.0716
    # N/mm^3 (E ~ 0.14 MPa over 2 mm of gel) puts a 35 mm-radius cylinder 0.5 mm deep at 4 N
    # and 1.7 mm at 25 N. A soft object adds its own compliance in series, as a layer of the
    # gel's thickness with the object's modulus (regrasp.sim.compliance.gel_series_factor).
    stiffness_n_mm3: float = 0.0716
    gel_thickness_mm: float = 2.0
    max_depth_mm: float = 3.0
    far_clip_mm: float = 5.0
    smoothing_mm: float = 0.25  # Gaussian sigma on the gap map: hides tessellation facets
    # The real sensor's pixel noise and frame offsets, measured on its calibration frames
    # (regrasp.sim.gelsight_noise); False gives Taxim's clean image.
    noise: bool = True

    def gel_modulus_pa(self) -> float:
        """The gel's Young's modulus implied by the spring bed: stiffness x thickness."""
        return self.stiffness_n_mm3 * self.gel_thickness_mm * 1e6  # N/mm^2 -> Pa


@dataclass(frozen=True)
class CameraConfig:
    """The fixed front RGB-D camera (the paper's Kinect2)."""

    rgb_height_px: int = 128
    rgb_width_px: int = 128
    depth_height_px: int = 128
    depth_width_px: int = 128
    fovy_deg: float = 50.0
    pos_m: tuple[float, float, float] = (0.48, 0.0, 0.32)
    target_m: tuple[float, float, float] = (0.0, 0.0, 0.04)
    # Depth as a Kinect v2 reports it (noise, flying pixels, no returns on dark, glossy and
    # clear surfaces: regrasp.sim.depth_sensor); False gives the renderer's exact depth.
    kinect_depth: bool = True


@dataclass(frozen=True)
class WorkspaceConfig:
    """Where the gripper (pad centre) may go and where objects are placed (m, world frame)."""

    x_range_m: tuple[float, float] = (-0.20, 0.20)
    y_range_m: tuple[float, float] = (-0.20, 0.20)
    z_range_m: tuple[float, float] = (0.01, 0.40)  # pad centre; pads end 9 mm below it
    object_xy_range_m: tuple[float, float] = (-0.10, 0.10)
    object_out_of_bounds_m: float = 0.16  # beyond: out of reach for grasp + regrasp

    def outside(self, pose, tolerance_m: float = 0.0) -> tuple[str, float, tuple] | None:
        """The first of x, y, z of ``pose`` outside its range, as (axis, value, (low, high));
        None when the position is inside (to ``tolerance_m``)."""
        ranges = (self.x_range_m, self.y_range_m, self.z_range_m)
        for axis, value, (lo, hi) in zip("xyz", pose[:3], ranges, strict=True):
            if not lo - tolerance_m <= float(value) <= hi + tolerance_m:
                return axis, float(value), (lo, hi)
        return None

    def clip_motion(self, base_pose, motion):
        """``motion`` (dx, dy, dz, ...; or rows of them) cut so that base_pose + motion stays
        inside (m); the other numbers unchanged."""
        m = np.array(motion, dtype=float)
        for axis, (lo, hi) in enumerate((self.x_range_m, self.y_range_m, self.z_range_m)):
            low, high = lo - base_pose[axis] + 1e-6, hi - base_pose[axis] - 1e-6
            m[..., axis] = np.clip(m[..., axis], low, high)
        return m


@dataclass(frozen=True)
class RegraspConfig:
    """The paper's regrasp protocol: how far one regrasp may move and turn (its force range is
    the gripper's), and how the first grasp is posed around the fitted cylinder."""

    max_translation_m: float = 0.02  # per axis, paper: [-2, +2] cm
    max_rotation_deg: float = 17.0  # paper: [-17, +17] degrees
    first_xy_perturbation_m: float = 0.01  # first grasp: cylinder centre + U(-p, p) in x, y
    first_top_margin_m: float = 0.015  # first z in [max(z min, h - finger length), h - margin]
    placement_tries: int = 5  # redraw an object's pose when it rolls out of the workspace


# The paper's candidates per decision (section IV-B): uniform draws in the ranges, and
# zero-motion changes of the force alone (plan.actions.sample_candidates).
PAPER_RANDOM_CANDIDATES = 4900
PAPER_FORCE_SWEEP = 100


@dataclass(frozen=True)
class ActionRanges:
    """One regrasp's ranges: motion per axis (m), rotation (deg), the new force (N). Derived
    from a SimConfig (``from_config``); every sampler, check and figure reads them here."""

    max_translation_m: float
    max_rotation_deg: float
    force_range_n: tuple[float, float]

    @classmethod
    def from_config(cls, cfg: SimConfig | None = None) -> ActionRanges:
        cfg = cfg or SimConfig()
        r, g = cfg.regrasp, cfg.gripper
        return cls(r.max_translation_m, r.max_rotation_deg, (g.min_force_n, g.max_force_n))

    @property
    def max_rotation_rad(self) -> float:
        return math.radians(self.max_rotation_deg)

    @property
    def low(self) -> np.ndarray:
        """(dx, dy, dz, dyaw, force) lower bounds (m, rad, N)."""
        m, r = self.max_translation_m, self.max_rotation_rad
        return np.array([-m, -m, -m, -r, self.force_range_n[0]])

    @property
    def high(self) -> np.ndarray:
        m, r = self.max_translation_m, self.max_rotation_rad
        return np.array([m, m, m, r, self.force_range_n[1]])

    def clip_force(self, force_n: float) -> float:
        return float(np.clip(force_n, *self.force_range_n))


# The robot's open-loop errors (regrasp.sim.open_loop; sources and reasons: docs/sim.md, "The
# robot's open-loop errors"). ``realistic`` is a Sawyer-class arm with a Kinect v2 calibrated to
# it as a careful eye-to-hand calibration gets it; ``ideal`` has none: the gripper goes exactly
# where the camera says, as every world before them did.
WORLDS = ("realistic", "ideal")
MAX_OPEN_LOOP_ERROR_M = 0.05  # a magnitude above this is no calibration: refused
MAX_OPEN_LOOP_ERROR_DEG = 10  # degrees


@dataclass(frozen=True)
class OpenLoopConfig:
    """What the robot believes against what is: the front camera's extrinsic calibration
    error (a rigid transform, per axis Gaussian), the arm's absolute positioning error on moves
    to a pose computed from the camera, and its repeatability on every move (per axis, m).
    ``calibration_seed`` None: each placement draws its own calibration (a set average is over
    setups); an integer: one calibration, drawn from it, for the whole run."""

    world: str = "realistic"
    # Easy_handeye's maintainer: a careful eye-to-base calibration reaches "a few millimeters
    # (less than 5)"; 2 mm per axis puts the median offset at 3.1 mm, 95% under 5.6 mm.
    camera_translation_sigma_m: float = 0.002
    # Halcon's eye-in-hand calibration of a D435i: mean angle error 0.66 degrees; 0.4 degrees
    # per axis gives a mean angle of 0.64 (the Maxwell mean, 1.6 sigma); 4 mm at 0.6 m.
    camera_rotation_sigma_deg: float = 0.4
    # An arm's absolute accuracy is "generally 20 or more times worse than its repeatability"
    # (docs/sim.md): 20 x 0.1 mm = +-2 mm as the same 3-sigma bound, 0.67 mm per axis.
    arm_absolute_sigma_m: float = 0.00067
    # Sawyer's published precision +-0.1 mm, read as ISO 9283's 3-sigma bound: 0.033 mm.
    arm_repeatability_sigma_m: float = 0.0000333
    calibration_seed: int | None = None

    def magnitudes(self) -> dict[str, float]:
        return {
            "camera_translation_sigma_m": self.camera_translation_sigma_m,
            "camera_rotation_sigma_deg": self.camera_rotation_sigma_deg,
            "arm_absolute_sigma_m": self.arm_absolute_sigma_m,
            "arm_repeatability_sigma_m": self.arm_repeatability_sigma_m,
        }

    @property
    def is_ideal(self) -> bool:
        """No error of any kind: the world of before, outcome for outcome."""
        return all(v == 0.0 for v in self.magnitudes().values())

    def validate(self) -> None:
        if self.world not in WORLDS:
            raise ConfigError("world", f"must be one of {', '.join(WORLDS)}, got {self.world!r}")
        for name, value in self.magnitudes().items():
            limit = MAX_OPEN_LOOP_ERROR_DEG if name.endswith("_deg") else MAX_OPEN_LOOP_ERROR_M
            unit = "degrees" if name.endswith("_deg") else "m"
            if not isinstance(value, (int, float)) or not 0.0 <= value <= limit:
                raise ConfigError(
                    f"open_loop.{name}", f"must be within [0, {limit:g}] {unit}, got {value!r}"
                )
        if self.world == "ideal" and not self.is_ideal:
            raise ConfigError("open_loop", "world 'ideal' has no errors: every magnitude is 0")
        seed = self.calibration_seed
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            raise ConfigError("calibration_seed", f"must be an integer >= 0, got {seed!r}")


IDEAL = OpenLoopConfig(
    world="ideal",
    camera_translation_sigma_m=0.0,
    camera_rotation_sigma_deg=0.0,
    arm_absolute_sigma_m=0.0,
    arm_repeatability_sigma_m=0.0,
)


def open_loop_config(world: str, calibration_seed: int | None = None) -> OpenLoopConfig:
    """The open-loop errors of ``world`` (one of ``WORLDS``)."""
    if world not in WORLDS:
        raise ConfigError("world", f"must be one of {', '.join(WORLDS)}, got {world!r}")
    base = IDEAL if world == "ideal" else OpenLoopConfig()
    cfg = replace(base, calibration_seed=calibration_seed)
    cfg.validate()
    return cfg


@dataclass(frozen=True)
class SimConfig:
    timestep_s: float = 0.002
    gripper: GripperConfig = field(default_factory=GripperConfig)
    gelsight_left: GelSightConfig = field(default_factory=GelSightConfig)
    gelsight_right: GelSightConfig = field(default_factory=GelSightConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    regrasp: RegraspConfig = field(default_factory=RegraspConfig)
    open_loop: OpenLoopConfig = field(default_factory=OpenLoopConfig)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> SimConfig:
        """The inverse of ``to_dict`` (as read back from JSON); unknown keys are an error. A
        config written before the open-loop errors existed was made in the ideal world."""
        if isinstance(d, dict) and "open_loop" not in d:
            d = {**d, "open_loop": asdict(IDEAL)}
        return config_from_dict(cls, d)

    def action_ranges(self) -> ActionRanges:
        return ActionRanges.from_config(self)

    def validate(self) -> None:
        self.open_loop.validate()
        for side in ("gelsight_left", "gelsight_right"):
            gs: GelSightConfig = getattr(self, side)
            if gs.calibration not in CALIBRATIONS:
                raise ConfigError(
                    f"{side}.calibration", f"must be one of {CALIBRATIONS}, got {gs.calibration!r}"
                )
            if not (8 <= gs.height_px <= 480 and 8 <= gs.width_px <= 640):
                raise ConfigError(
                    f"{side} resolution",
                    f"must be within 8x8 .. 480x640 (Taxim's "
                    f"native), got {gs.height_px}x{gs.width_px}",
                )
            if gs.height_px * 4 != gs.width_px * 3:
                raise ConfigError(
                    f"{side} resolution",
                    f"must keep Taxim's 3:4 aspect (e.g. 120x160, "
                    f"240x320), got {gs.height_px}x{gs.width_px}",
                )
        g = self.gripper
        if not 0 < g.min_force_n < g.max_force_n:
            raise ConfigError("gripper force range", "must satisfy 0 < min_force_n < max_force_n")
        if not 0 < g.close_speed_m_s <= g.max_speed_m_s or not 0 < g.open_speed_m_s:
            raise ConfigError(
                "gripper speeds",
                f"must be positive, closing at most the "
                f"gripper's top speed {g.max_speed_m_s:g} m/s",
            )
        r = self.regrasp
        if not (r.max_translation_m > 0 and r.max_rotation_deg > 0 and r.placement_tries >= 1):
            raise ConfigError("regrasp", f"needs positive ranges and placement tries, got {r}")


def with_world(cfg: SimConfig | None, world: str, calibration_seed: int | None = None) -> SimConfig:
    """``cfg`` (default: the default world) with the open-loop errors of ``world``."""
    return replace(cfg or SimConfig(), open_loop=open_loop_config(world, calibration_seed))


def with_tactile_resolution(cfg: SimConfig, height_px: int, width_px: int) -> SimConfig:
    """The same config with both GelSights at another resolution."""
    left = replace(cfg.gelsight_left, height_px=height_px, width_px=width_px)
    right = replace(cfg.gelsight_right, height_px=height_px, width_px=width_px)
    return replace(cfg, gelsight_left=left, gelsight_right=right)


def config_from_dict(cls, d: dict):
    """A (nested, frozen) config dataclass from its ``asdict`` form; lists become tuples where
    the field is a tuple. Unknown keys raise ConfigError."""
    if not isinstance(d, dict):
        raise ConfigError(cls.__name__, f"must be a mapping, got {d!r}")
    hints = typing.get_type_hints(cls)
    known = {f.name for f in fields(cls)}
    unknown = set(d) - known
    if unknown:
        raise ConfigError(cls.__name__, f"has unknown field(s) {sorted(unknown)}")
    kwargs = {}
    for name, value in d.items():
        hint = hints[name]
        if is_dataclass(hint):
            value = config_from_dict(hint, value)
        elif typing.get_origin(hint) is tuple:
            value = tuple(value)
        kwargs[name] = value
    return cls(**kwargs)
