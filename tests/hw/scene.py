"""A recorded scene for the hardware tests: a depth image ray-cast from a camera in front of
a table with a box on it (the geometry known exactly), and GelSight frames."""

from __future__ import annotations

import numpy as np

INTRINSICS = (150.0, 150.0, 79.5, 59.5)  # fx, fy, cx, cy of a 160 x 120 depth image
HW = (120, 160)
BOX_CENTRE, BOX_HALF, BOX_HEIGHT = np.array([0.02, -0.01]), 0.03, 0.10


def camera_to_table(position=(0.55, 0.0, 0.40), target=(0.0, 0.0, 0.05)) -> np.ndarray:
    """The 4 x 4 pose of an optical frame (x right, y down, z forward) looking at target."""
    pos, f = np.asarray(position, float), np.asarray(target, float) - position
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    d = np.cross(f, r)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([r, d, f], axis=1)
    pose[:3, 3] = pos
    return pose


def depth_image_m(pose: np.ndarray) -> np.ndarray:
    """Depth along the optical axis (m) of the table z = 0 and the box, per pixel."""
    fx, fy, cx, cy = INTRINSICS
    v, u = np.indices(HW, dtype=float)
    rays = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones(HW)], -1) @ pose[:3, :3].T
    o = pose[:3, 3]
    t_table = np.where(rays[..., 2] < 0, -o[2] / np.minimum(rays[..., 2], -1e-9), np.inf)
    lo = np.array([*(BOX_CENTRE - BOX_HALF), 0.0])
    hi = np.array([*(BOX_CENTRE + BOX_HALF), BOX_HEIGHT])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / rays, (hi - o) / rays
    near = np.nanmax(np.minimum(t1, t2), axis=-1)
    far = np.nanmin(np.maximum(t1, t2), axis=-1)
    t_box = np.where((near <= far) & (near > 0), near, np.inf)
    return np.minimum(t_table, t_box)  # the ray's z in the camera frame is 1 per unit t


def gel_frame(contact: bool, hw=(60, 80)) -> np.ndarray:
    """A GelSight frame: a smooth background and, in contact, a bright patch."""
    yy, xx = np.mgrid[0 : hw[0], 0 : hw[1]]
    img = np.stack([xx * 2, yy * 3, np.full_like(xx, 110)], -1)
    if contact:
        img[20:40, 25:55] += 60
    return img.astype(np.uint8)
