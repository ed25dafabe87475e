"""What the simulator knows of a state and no sensor shows: the privileged state.

A dataset example stores it (schema 5: ``fields.PRIVILEGED_FIELDS``) and a teacher reads it
(``regrasp.model.teacher``): the object's true pose, where the robot's camera calibration
puts it, and where the gripper really is. The object's own properties (size, mass, friction,
softness, centre of mass) come from its object set (``object_properties``); nothing here is
ever part of the robot's observation.
"""

from __future__ import annotations

import mujoco
import numpy as np

from regrasp import fields as F
from regrasp.sim.objects import ObjectSpec

# object_properties(spec), in this order
PROPERTY_NAMES = (
    "half_extent_x_m",
    "half_extent_y_m",
    "half_extent_z_m",
    "mass_kg",
    "friction",
    "softness",
    "com_x_m",
    "com_y_m",
    "com_z_m",
)


def object_properties(spec: ObjectSpec) -> np.ndarray:
    """The object's properties a teacher reads (``PROPERTY_NAMES``), float32."""
    values = [*spec.half_extents_m(), spec.mass_kg, spec.friction, spec.softness, *spec.com_m]
    return np.asarray(values, dtype=np.float32)


def _quat(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(mat, dtype=float).reshape(9))
    return q


def believed_object_pose(world) -> np.ndarray:
    """The object's pose (x, y, z, quat w x y z) as the robot's camera calibration places it:
    the true pose seen from the true camera, put where the robot believes the camera is (the
    true pose in the ideal world)."""
    pos, quat = world.object_position(), world.object_quat()
    true_pos, true_mat = world.front_camera_pose()
    pos_b, mat_b = world.believed_camera_pose()
    in_camera = true_mat.T @ (pos - true_pos)
    rotation = mat_b @ true_mat.T
    obj_mat = np.zeros(9)
    mujoco.mju_quat2Mat(obj_mat, np.asarray(quat, dtype=float))
    return np.concatenate([pos_b + mat_b @ in_camera, _quat(rotation @ obj_mat.reshape(3, 3))])


def privileged_state(world) -> dict[str, np.ndarray]:
    """The privileged fields of the state ``world`` is in now (float32, as stored)."""
    return {
        F.OBJECT_POSE: np.concatenate([world.object_position(), world.object_quat()]).astype(
            np.float32
        ),
        F.OBJECT_POSE_BELIEVED: believed_object_pose(world).astype(np.float32),
        F.GRIPPER_POSE_TRUE: world.true_pose().astype(np.float32),
    }


def privileged_observation(world) -> dict[str, np.ndarray]:
    """``privileged_state`` plus the object's properties: what a teacher needs to score a
    state's candidate actions in simulation (``regrasp.policy.teacher``)."""
    return {**privileged_state(world), F.OBJECT_PROPERTIES: object_properties(world.object)}


def observe(world, privileged: bool = False) -> dict:
    """The robot's observation; with ``privileged`` (a teacher's policy:
    ``reads_world_state``) the simulator's state beside it (``privileged_observation``)."""
    obs = world.observe()
    if privileged:
        obs.update(privileged_observation(world))
    return obs
