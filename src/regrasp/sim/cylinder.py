"""Cylinder fitting from the front depth camera: the paper's engineered grasp proposal.

As the authors' public robot code does: a RANSAC plane for the table, the points above it,
height as the 99.7th percentile of point heights, centre as the median x, y and radius as the
95th percentile of horizontal distance: robust statistics, so stray pixels do not move the grasp.

One camera sees only the near side of an object, so the median of its points lies between the
centre and the camera (by about 2 cm on our training objects). Given the camera position, the
fit corrects this with the same kind of statistics: across the line of sight the median is
unbiased and the 95th percentile of the lateral spread is the radius; along it, the centre
lies one radius behind the 5th percentile (the near surface). ``camera_pos_m=None`` gives the
authors' plain median.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from regrasp.errors import RegraspError


class CylinderFitError(RegraspError):
    """Too few points above the table to fit anything."""


@dataclass(frozen=True)
class Cylinder:
    """An enclosing vertical cylinder, in the world frame (m)."""

    centre_x_m: float
    centre_y_m: float
    radius_m: float
    height_m: float  # above the table plane
    n_points: int


def fit_plane_ransac(
    points: np.ndarray, rng: np.random.Generator, iterations: int = 100, inlier_m: float = 0.003
) -> tuple[np.ndarray, float]:
    """Dominant plane n . p + d = 0 (unit n pointing up), refined on its inliers."""
    if len(points) < 3:
        raise CylinderFitError(f"need at least 3 points for a plane, got {len(points)}")
    best, best_count = None, -1
    for _ in range(iterations):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        n = np.cross(b - a, c - a)
        norm = np.linalg.norm(n)
        if norm < 1e-12:
            continue
        n /= norm
        count = int((np.abs(points @ n - n @ a) < inlier_m).sum())
        if count > best_count:
            best, best_count = (n, -float(n @ a)), count
    if best is None:
        raise CylinderFitError("all sampled point triples were degenerate")
    n, d = best
    inliers = points[np.abs(points @ n + d) < inlier_m]
    centroid = inliers.mean(axis=0)
    n = np.linalg.svd(inliers - centroid, full_matrices=False)[2][-1]
    if n[2] < 0:
        n = -n
    return n, -float(n @ centroid)


def fit_cylinder(
    points: np.ndarray,
    rng: np.random.Generator,
    camera_pos_m: np.ndarray | None = None,
    min_height_m: float = 0.005,
    xy_bound_m: float = 0.3,
    min_points: int = 20,
) -> Cylinder:
    """Fit the enclosing cylinder of what stands on the table, from a world point cloud that
    includes the table (``World.scene_point_cloud()``) seen from ``camera_pos_m``."""
    points = points[np.all(np.abs(points[:, :2]) < xy_bound_m, axis=1)]
    n, d = fit_plane_ransac(points, rng)
    heights = points @ n + d
    above = points[heights > min_height_m]
    if len(above) < min_points:
        raise CylinderFitError(
            f"only {len(above)} points lie more than {min_height_m * 1000:.0f} mm above the table"
        )
    h = heights[heights > min_height_m]
    cx, cy = np.median(above[:, 0]), np.median(above[:, 1])
    if camera_pos_m is not None:
        cx, cy = _correct_for_view(above[:, :2], np.array([cx, cy]), np.asarray(camera_pos_m))
    radial = np.hypot(above[:, 0] - cx, above[:, 1] - cy)
    return Cylinder(
        centre_x_m=float(cx),
        centre_y_m=float(cy),
        radius_m=float(np.percentile(radial, 95)),
        height_m=float(np.percentile(h, 99.7)),
        n_points=len(above),
    )


def _correct_for_view(
    xy: np.ndarray, median_xy: np.ndarray, camera_pos_m: np.ndarray
) -> tuple[float, float]:
    """Centre of the visible points' footprint, corrected for seeing only the near side."""
    view = median_xy - camera_pos_m[:2]
    view /= np.linalg.norm(view)
    lateral_axis = np.array([-view[1], view[0]])
    along = xy @ view
    lateral = xy @ lateral_axis
    lat_c = np.median(lateral)
    radius = np.percentile(np.abs(lateral - lat_c), 95)
    along_c = np.percentile(along, 5) + radius
    centre = along_c * view + lat_c * lateral_axis
    return float(centre[0]), float(centre[1])


def fitted_cylinder(
    points: np.ndarray, camera_pos: np.ndarray, rng: np.random.Generator
) -> Cylinder | None:
    """``fit_cylinder``, or None when there is nothing above the table to fit."""
    try:
        return fit_cylinder(points, rng, camera_pos)
    except CylinderFitError:
        return None
