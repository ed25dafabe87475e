"""Typed, frozen configuration of the simulated world. Units are in the field names."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

# Taxim's GelSight calibration: 640x480 pixels at 0.0295 mm/pixel. Keeping this field of view
# keeps the optics calibrated; lower resolutions resample the same 18.88 x 14.16 mm area.
TAXIM_FOV_W_MM = 640 * 0.0295
TAXIM_FOV_H_MM = 480 * 0.0295
CALIBRATIONS = ("gelsight", "gelsight_mini")


@dataclass(frozen=True)
class GripperConfig:
    """A WSG-50-class parallel gripper on a floating, gravity-compensated x/y/z/yaw base."""

    max_opening_m: float = 0.110
    min_force_n: float = 4.0
    max_force_n: float = 25.0
    close_speed_m_s: float = 0.04  # per finger; WSG-50 grasps at up to 420 mm/s, slower is gentler
    open_speed_m_s: float = 0.08
    finger_length_m: float = 0.075  # pad centre to palm
    pad_half_w_m: float = 0.012  # sensor area 24 x 18 mm (paper), horizontal
    pad_half_h_m: float = 0.009  # vertical
    move_speed_m_s: float = 0.10
    turn_speed_rad_s: float = 1.0
    # Elastomer friction grows with the real contact area: a pad's friction coefficient is
    # mu * (1 - w + w * sqrt(fraction of the imaged gel in contact)), so a pad that touches
    # the object only along an edge holds less than one that is fully covered.
    gel_area_friction_weight: float = 0.6
    lift_height_m: float = 0.10
    hold_s: float = 4.0  # paper: lift and wait in the air for 4 s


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
    # and 1.7 mm at 25 N. A soft object adds its own compliance in series.
    stiffness_n_mm3: float = 0.0716
    softness_gain: float = 2.0  # softness 1 makes the contact 3x as compliant
    max_depth_mm: float = 3.0
    far_clip_mm: float = 5.0
    smoothing_mm: float = 0.25  # Gaussian sigma on the gap map: hides tessellation facets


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


@dataclass(frozen=True)
class WorkspaceConfig:
    """Where the gripper (pad centre) may go and where objects are placed (m, world frame)."""

    x_range_m: tuple[float, float] = (-0.20, 0.20)
    y_range_m: tuple[float, float] = (-0.20, 0.20)
    z_range_m: tuple[float, float] = (0.01, 0.40)  # pad centre; pads end 9 mm below it
    object_xy_range_m: tuple[float, float] = (-0.10, 0.10)
    object_out_of_bounds_m: float = 0.16  # beyond: out of reach for grasp + regrasp

    def clip_motion(self, base_pose, motion):
        """``motion`` (dx, dy, dz, ...) cut so that base_pose + motion stays inside (m)."""
        m = np.array(motion, dtype=float)
        for axis, (lo, hi) in enumerate((self.x_range_m, self.y_range_m, self.z_range_m)):
            m[axis] = np.clip(m[axis], lo - base_pose[axis] + 1e-6, hi - base_pose[axis] - 1e-6)
        return m


@dataclass(frozen=True)
class SimConfig:
    timestep_s: float = 0.002
    gripper: GripperConfig = field(default_factory=GripperConfig)
    gelsight_left: GelSightConfig = field(default_factory=GelSightConfig)
    gelsight_right: GelSightConfig = field(default_factory=GelSightConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)

    def to_dict(self) -> dict:
        return asdict(self)

    def validate(self) -> None:
        for side in ("gelsight_left", "gelsight_right"):
            gs: GelSightConfig = getattr(self, side)
            if gs.calibration not in CALIBRATIONS:
                raise ValueError(
                    f"{side}.calibration must be one of {CALIBRATIONS}, got {gs.calibration!r}"
                )
            if not (8 <= gs.height_px <= 480 and 8 <= gs.width_px <= 640):
                raise ValueError(
                    f"{side} resolution must be within 8x8 .. 480x640 (Taxim's "
                    f"native), got {gs.height_px}x{gs.width_px}"
                )
            if gs.height_px * 4 != gs.width_px * 3:
                raise ValueError(
                    f"{side} resolution must keep Taxim's 3:4 aspect (e.g. 120x160, "
                    f"240x320), got {gs.height_px}x{gs.width_px}"
                )
        g = self.gripper
        if not 0 < g.min_force_n < g.max_force_n:
            raise ValueError("gripper force range must satisfy 0 < min_force_n < max_force_n")


def with_tactile_resolution(cfg: SimConfig, height_px: int, width_px: int) -> SimConfig:
    """The same config with both GelSights at another resolution."""
    left = replace(cfg.gelsight_left, height_px=height_px, width_px=width_px)
    right = replace(cfg.gelsight_right, height_px=height_px, width_px=width_px)
    return replace(cfg, gelsight_left=left, gelsight_right=right)
