"""How an object rests on the table: the orientation it is set down in.

The paper's robot put each object back down the way it held it, upright, and let go. An object
that can stand upright (its centre of mass above its support, with a restoring tilt) stays so;
one that cannot (an ellipsoid on its tip, a rubber duck whose centre of mass is above its
body's radius of curvature, a convex rock) tips over. Either way it must then rest where it
was put: in this world the tipping used to turn into rolling that carried objects up to 17 cm
and off the table before the gripper arrived.

``resting_quat(spec)`` finds the resting orientation quasi-statically, with the world's own
contact geometry: the object alone on a plane, let go from upright tilted by 0.5 degrees (so
that no unstable balance survives by symmetry), with its free joint heavily damped and no
rolling resistance, so it tips into the nearest minimum of its potential energy without
gathering speed. The scene then sets the
object down already in that orientation (turned by the placement's yaw), and nothing moves
after placement but a ball that is pushed.
"""

from __future__ import annotations

import functools
import math

import mujoco
import numpy as np

from regrasp.sim.objects import ObjectSpec, PartSpec, mesh_vertices, quat_to_mat
from regrasp.sim.scene import CONTACT_ALL, object_xml

RELEASE_TILT_RAD = math.radians(0.5)
RELEASE_TILT_AXIS = (1.0, 0.618, 0.0)  # not a symmetry axis: nothing comes to rest on a saddle
# Quasi-static settling: linear damping per kg (1/s) and angular damping per kg m^2 (1/s).
# 20/s makes a 0.1 kg object's free fall overdamped within 50 ms, and its tipping slow.
SETTLE_DAMPING_PER_S = 20.0
SETTLE_MAX_S = 20.0
SETTLE_TIMESTEP_S = 0.002


@functools.lru_cache(maxsize=512)
def resting_quat(spec: ObjectSpec) -> tuple[float, float, float, float]:
    """The object's resting orientation (quaternion w x y z, before the placement's yaw)."""
    axis = np.array(RELEASE_TILT_AXIS) / np.linalg.norm(RELEASE_TILT_AXIS)
    tilt = (math.cos(RELEASE_TILT_RAD / 2), *(math.sin(RELEASE_TILT_RAD / 2) * axis))
    lo, hi = spec.bounds_m()
    asset, body = object_xml(spec, (0.0, 0.0, float(np.abs(hi - lo).max()) + 0.002), tilt)
    xml = f"""<mujoco><option timestep="{SETTLE_TIMESTEP_S}" integrator="implicitfast"/>
      <asset>{asset}</asset><worldbody>
      <geom type="plane" size="2 2 0.1" contype="{CONTACT_ALL}" conaffinity="{CONTACT_ALL}"/>
      {body}</worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    model.geom_friction[:, 2] = 0.0  # no rolling resistance: tip into the potential's minimum
    half = spec.half_extents_m()
    radius_sq = float(half @ half)
    model.dof_damping[:3] = SETTLE_DAMPING_PER_S * spec.mass_kg
    model.dof_damping[3:6] = SETTLE_DAMPING_PER_S * spec.mass_kg * radius_sq
    data = mujoco.MjData(model)
    steps = int(0.1 / SETTLE_TIMESTEP_S)
    mujoco.mj_step(model, data, steps)
    while data.time < SETTLE_MAX_S:
        mujoco.mj_step(model, data, steps)
        if np.abs(data.qvel[:3]).max() < 1e-5 and np.abs(data.qvel[3:]).max() < 1e-4:
            break
    quat = np.array(data.qpos[3:7]) / np.linalg.norm(data.qpos[3:7])
    return tuple(float(v) for v in quat)  # type: ignore[return-value]


def _part_points(part: PartSpec, n: int = 24) -> np.ndarray:
    """Points on a primitive's surface (exact for boxes), in the object's authored frame."""
    s = np.asarray(part.size)
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(-np.pi / 2, np.pi / 2, n))
    sphere = np.stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)], -1).reshape(-1, 3)
    if part.shape == "box":
        pts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * s
    elif part.shape == "sphere":
        pts = sphere * s[0]
    elif part.shape == "ellipsoid":
        pts = sphere * s
    elif part.shape == "cylinder":
        ring = np.stack([np.cos(u[0]), np.sin(u[0])], -1) * s[0]
        pts = np.concatenate([np.c_[ring, np.full(n, z)] for z in (-s[1], s[1])])
    else:  # capsule: a cylinder of half-length s[1] with hemispherical ends of radius s[0]
        pts = sphere * s[0]
        pts[:, 2] += np.sign(pts[:, 2]) * s[1]
    return pts @ quat_to_mat(part.quat).T + np.asarray(part.pos)


def surface_points(spec: ObjectSpec) -> np.ndarray:
    """Points on the object's surface (its convex hull's support), in the object frame."""
    if spec.shape == "mesh":
        pts = mesh_vertices(spec.mesh_path) * np.asarray(spec.mesh_scale)
    else:
        parts = spec.parts or (PartSpec(spec.shape, spec.size, (0.0, 0.0, 0.0)),)
        pts = np.concatenate([_part_points(p) for p in parts])
    lo, hi = spec.bounds_m()
    return pts - (lo + hi) / 2


@functools.lru_cache(maxsize=512)
def resting_extent_m(spec: ObjectSpec) -> tuple[float, float]:
    """(height of the object frame above the table, height of its top) when resting (m)."""
    z = surface_points(spec) @ quat_to_mat(resting_quat(spec))[2]
    return float(-z.min()), float(z.max() - z.min())


def yawed(quat, yaw_rad: float) -> np.ndarray:
    """``quat`` (w x y z) turned by ``yaw_rad`` about the world's vertical."""
    out = np.empty(4)
    turn = np.array([np.cos(yaw_rad / 2), 0.0, 0.0, np.sin(yaw_rad / 2)])
    mujoco.mju_mulQuat(out, turn, np.asarray(quat, dtype=float))
    return out
