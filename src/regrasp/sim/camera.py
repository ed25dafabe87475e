"""Front RGB-D camera geometry: pinhole intrinsics and depth -> world-frame point clouds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels (MuJoCo cameras have square pixels, centred principal point)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @classmethod
    def from_fovy(cls, fovy_deg: float, height: int, width: int) -> Intrinsics:
        f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2)
        return cls(fx=f, fy=f, cx=(width - 1) / 2, cy=(height - 1) / 2, width=width, height=height)

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


def depth_to_points(
    depth_m: np.ndarray, intr: Intrinsics, cam_pos: np.ndarray, cam_mat: np.ndarray
) -> np.ndarray:
    """(H*W, 3) world points from a depth image (m along the optical axis).

    MuJoCo cameras look along their local -z with +y up; ``cam_mat`` is the camera's 3x3
    world orientation (data.cam_xmat reshaped), ``cam_pos`` its position.
    """
    v, u = np.indices(depth_m.shape, dtype=np.float64)
    z = depth_m.astype(np.float64)
    x_cam = (u - intr.cx) / intr.fx * z
    y_cam = -(v - intr.cy) / intr.fy * z
    pts_cam = np.stack([x_cam, y_cam, -z], axis=-1).reshape(-1, 3)
    return pts_cam @ cam_mat.T + cam_pos


def object_points(
    depth_m: np.ndarray,
    intr: Intrinsics,
    cam_pos: np.ndarray,
    cam_mat: np.ndarray,
    table_z_m: float = 0.0,
    min_height_m: float = 0.003,
    max_range_m: float = 3.0,
    xy_bound_m: float = 0.3,
) -> np.ndarray:
    """World points above the table (table and far background removed), (N, 3)."""
    pts = depth_to_points(depth_m, intr, cam_pos, cam_mat)
    valid = depth_m.reshape(-1) < max_range_m
    valid &= pts[:, 2] > table_z_m + min_height_m
    valid &= np.all(np.abs(pts[:, :2]) < xy_bound_m, axis=1)
    return pts[valid]
