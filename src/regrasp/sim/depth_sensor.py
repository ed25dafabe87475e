"""The front depth camera as a Kinect v2 (time of flight) sees: noise, flying pixels, holes.

Applied to the renderer's exact depth (``Sensing.front_depth``); every value is from a source
in docs/sim.md ("Front depth"):

- **Axial noise** (Fankhauser et al., ICAR 2015, Kinect v2): sigma_z [mm] = 1.5 - 0.5 z +
  0.3 z^2 + 0.1 z^1.5 theta^2 / (pi/2 - theta)^2, z in m, theta the angle between the ray and
  the surface normal; Gaussian, independent per pixel and frame.
- **Return amplitude**: a Lambertian surface returns light in proportion to its albedo and
  cos(theta). A pixel is invalid (no return: the far value, as the background) below
  ``MIN_RELATIVE_AMPLITUDE`` of a matte surface's head-on return, and its noise grows as the
  shot noise of a weaker return, 1 / sqrt(relative albedo).
- **Materials** (the object's ``material`` field): ``matte`` (relative albedo 1), ``dark``
  (0.2: a black surface reflects about a fifth of what a mid-grey one does), ``glossy`` (0.3:
  glossy plastics and metals send most light into the specular lobe, away from the sensor),
  ``transparent`` (clear plastic and glass: no diffuse return; the light passes through and
  the pixel reads what lies behind, the table, except within ``SPECULAR_LOBE_DEG`` of normal
  incidence, where the surface's Fresnel reflection returns).
- **Flying pixels**: a pixel next to a depth jump of more than ``EDGE_JUMP_MM`` mixes the two
  surfaces' returns; it reads w of the way to its neighbour across the jump, w ~ U(0, 0.5).

The noise is drawn from a generator the caller passes (``Sensing`` seeds it from the world's
state, so a replay sees the same frame).
"""

from __future__ import annotations

import math

import numpy as np

from regrasp.sim.camera import Intrinsics, depth_to_points
from regrasp.sim.objects import MATERIALS

RELATIVE_ALBEDO = {"matte": 1.0, "dark": 0.2, "glossy": 0.3, "transparent": 0.0}
MIN_RELATIVE_AMPLITUDE = 0.1  # a matte surface returns up to 84 degrees, a dark one to 60
SPECULAR_LOBE_DEG = 10.0
EDGE_JUMP_MM = 20.0
MAX_FLYING_MIX = 0.5
assert set(RELATIVE_ALBEDO) == set(MATERIALS)
OBJECT_MATCH_M = 0.002  # a scene pixel within this of the object-only render is the object's


def axial_sigma_m(z_m: np.ndarray, theta_rad: np.ndarray) -> np.ndarray:
    """Kinect v2 axial noise (m) at range ``z_m`` and incidence ``theta_rad`` (Fankhauser)."""
    theta = np.minimum(theta_rad, math.radians(89.0))
    sigma_mm = (
        1.5 - 0.5 * z_m + 0.3 * z_m**2 + 0.1 * z_m**1.5 * theta**2 / (math.pi / 2 - theta) ** 2
    )
    return sigma_mm / 1000.0


def _incidence_rad(points: np.ndarray, cam_pos: np.ndarray) -> np.ndarray:
    """Angle between each pixel's ray and the surface normal, from neighbouring points."""
    du = np.gradient(points, axis=1)
    dv = np.gradient(points, axis=0)
    normal = np.cross(du, dv)
    ray = points - cam_pos
    cos = np.abs(np.sum(normal * ray, axis=-1))
    cos /= np.linalg.norm(normal, axis=-1) * np.linalg.norm(ray, axis=-1) + 1e-12
    return np.arccos(np.clip(cos, 0.0, 1.0))


def _table_depth_m(intr: Intrinsics, shape, cam_pos, cam_mat, half_size_m: float) -> np.ndarray:
    """Depth (along the optical axis) at which each pixel's ray meets the table top z = 0;
    inf where it misses the table."""
    ones = np.ones(shape)
    points = depth_to_points(ones, intr, cam_pos, cam_mat).reshape(*shape, 3)
    ray = points - cam_pos  # the point at unit depth along each ray
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ray[..., 2] < 0, -cam_pos[2] / ray[..., 2], np.inf)
    hit = cam_pos[:2] + t[..., None] * ray[..., :2]
    t[np.any(np.abs(hit) > half_size_m, axis=-1)] = np.inf
    return t


def _flying_pixels(depth: np.ndarray, far_m: float, rng: np.random.Generator) -> np.ndarray:
    """Pixels beside a depth jump read part of the way to the neighbour across it (between
    two surfaces that both return: a hole has nothing to mix)."""
    out = depth.copy()
    padded = np.pad(depth, 1, mode="edge")
    h, w = depth.shape
    neighbours = np.stack(
        [
            padded[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
            for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1))
        ]
    )
    jump = neighbours - depth
    k = np.argmax(np.abs(jump), axis=0)
    other = np.take_along_axis(neighbours, k[None], axis=0)[0]
    edge = (np.abs(other - depth) > EDGE_JUMP_MM / 1000.0) & (other < far_m) & (depth < far_m)
    mix = rng.uniform(0.0, MAX_FLYING_MIX, size=depth.shape)
    out[edge] = depth[edge] + mix[edge] * (other[edge] - depth[edge])
    return out


def kinect_depth(
    clean_m: np.ndarray,
    object_only_m: np.ndarray,
    material: str,
    intr: Intrinsics,
    cam_pos: np.ndarray,
    cam_mat: np.ndarray,
    far_m: float,
    table_half_size_m: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """The depth (m, float32) a Kinect v2 would report for the exact render ``clean_m``;
    ``object_only_m`` is the render of the object alone, which says which pixels are the
    object's (their ``material`` applies; everything else is matte). No return: ``far_m``."""
    shape = clean_m.shape
    depth = clean_m.astype(np.float64)
    valid_in = depth < far_m * 0.999
    is_object = valid_in & (np.abs(object_only_m - depth) < OBJECT_MATCH_M)
    points = depth_to_points(depth, intr, cam_pos, cam_mat).reshape(*shape, 3)
    theta = _incidence_rad(points, cam_pos)
    albedo = np.where(is_object, RELATIVE_ALBEDO[material], 1.0)
    if material == "transparent":
        behind = _table_depth_m(intr, shape, cam_pos, cam_mat, table_half_size_m)
        see_through = is_object & (theta > math.radians(SPECULAR_LOBE_DEG))
        depth = np.where(see_through, behind, depth)
        albedo = np.where(is_object, np.where(see_through, 1.0, RELATIVE_ALBEDO["glossy"]), albedo)
        valid_in &= np.isfinite(depth)
        depth = np.where(np.isfinite(depth), depth, far_m)
    amplitude = albedo * np.cos(theta)
    valid = valid_in & (amplitude >= MIN_RELATIVE_AMPLITUDE)
    sigma = axial_sigma_m(depth, theta) / np.sqrt(np.maximum(albedo, MIN_RELATIVE_AMPLITUDE))
    noisy = depth + rng.standard_normal(shape) * sigma
    noisy = _flying_pixels(np.where(valid, noisy, far_m), far_m, rng)
    noisy = np.where(valid, noisy, far_m)
    return np.clip(noisy, 0.0, far_m).astype(np.float32)
