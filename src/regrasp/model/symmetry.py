"""The parallel gripper's half-turn symmetry, as an input canonicalisation (not the paper's).

Turned half a turn about the vertical, the gripper is itself with its fingers exchanged: the
left finger (on +y of the gripper frame) and its GelSight camera land where the right ones
were, axes and all (``regrasp.sim.scene._finger_xml``). So the state at yaw theta is the state
at theta - pi with the two GelSight images exchanged, the front camera sees the same gripper,
and a regrasp's world-frame motion and turn do the same thing from either; only the motion in
the gripper frame changes sign in x and y. The data's first grasps have their yaw in
[-pi/2, pi/2) (``regrasp.sim.episode.first_grasp_pose``); a policy that keeps turning one way
leaves that range after a few regrasps and is scored on poses no first grasp had. With
``ModelConfig.half_turn`` the network reads every state in that range: the pose's yaw taken
modulo pi, and for an odd number of half-turns the GelSights exchanged and the gripper-frame
motion's x and y negated. States inside the range read exactly as before.
"""

from __future__ import annotations

import math

import torch

from regrasp import fields as F
from regrasp.data.dataset import GRIPPER_FRAME_COLUMNS, YAW_COLUMN

GRIPPER_FRAME_XY = slice(GRIPPER_FRAME_COLUMNS.start, GRIPPER_FRAME_COLUMNS.start + 2)


def half_turns(yaw_rad: torch.Tensor) -> torch.Tensor:
    """How many half-turns (integer tensor) take ``yaw_rad`` into [-pi/2, pi/2)."""
    return torch.floor((yaw_rad.double() + math.pi / 2) / math.pi).long()


def canonical_action_vectors(vectors: torch.Tensor) -> torch.Tensor:
    """(N, 13) action vectors with the pose's yaw in [-pi/2, pi/2) and, where that took an
    odd number of half-turns, the gripper-frame x and y negated (a new tensor)."""
    out = vectors.clone()
    k = half_turns(out[:, YAW_COLUMN])
    out[:, YAW_COLUMN] = (out[:, YAW_COLUMN].double() - k * math.pi).to(out.dtype)
    sign = 1.0 - 2.0 * (k % 2).to(out.dtype)
    out[:, GRIPPER_FRAME_XY] = out[:, GRIPPER_FRAME_XY] * sign[:, None]
    return out


def exchanged_sides(pose: torch.Tensor) -> torch.Tensor:
    """(B,) bool: the states (poses (B, 4)) whose GelSights the canonical view exchanges."""
    return half_turns(pose[:, 3]) % 2 == 1


def half_turned_state(state: dict) -> dict:
    """The same physical state read the other way round (a new dict; the images are shared):
    the two GelSights' frames and backgrounds exchanged and the pose's yaw a half-turn
    towards zero (into [-pi/2, pi/2) from outside it, out of it from inside)."""
    out = dict(state)
    for side, other in (F.SIDES, F.SIDES[::-1]):
        out[F.TACTILE[side]] = state[F.TACTILE[other]]
        out[F.TACTILE_BACKGROUND[side]] = state[F.TACTILE_BACKGROUND[other]]
    pose = torch.as_tensor(state[F.POSE]).clone()
    pose[3] = pose[3] - math.pi * (1.0 if float(pose[3]) >= 0 else -1.0)
    out[F.POSE] = pose
    return out
