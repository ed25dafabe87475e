"""The names of every observation and example field, and the tactile difference image: one home.

The world's observation, the trial's examples, the dataset's columns, the network's inputs,
the normalisation, the montage and the analyses all use these names; none spells them itself.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

SIDES = ("left", "right")  # the two GelSights, one per finger

# Observation (World.observe, the Gymnasium env) ...
RGB = "rgb"  # front camera, uint8 H x W x 3
DEPTH = "depth"  # front camera, metric depth (m), H x W
TACTILE = {s: f"tactile_{s}" for s in SIDES}  # GelSight image now, uint8 H x W x 3
TACTILE_BACKGROUND = {s: f"tactile_{s}_background" for s in SIDES}  # just before the close
POSE = "pose"  # gripper x, y, z (m), yaw (rad)
FORCE = "force"  # commanded grasping force (N), 0 with open fingers
OBSERVATION_KEYS = (RGB, DEPTH, *TACTILE.values(), *TACTILE_BACKGROUND.values(), POSE, FORCE)
# The images a state is made of (stored in the dataset, read by the network).
IMAGE_FIELDS = (
    RGB,
    TACTILE["left"],
    TACTILE["right"],
    TACTILE_BACKGROUND["left"],
    TACTILE_BACKGROUND["right"],
)

# ... and an example of the dataset (with POSE and the IMAGE_FIELDS).
ACTION = "action"  # dx, dy, dz (m), dyaw (rad), force change (N)
ACTION_GRIPPER_FRAME = "action_gripper_frame"  # dx, dy, dz in the state's gripper frame (m)
ACTION_VECTOR = "action_vector"  # the network's 13 numbers (data.dataset.action_vector)
FORCE_BEFORE = "force_before"  # N, the state's grasp force
FORCE_AFTER = "force_after"  # N, the force of the regrasp
LABEL_SIM = "label_sim"  # 1: still held after the hold (simulator's ground truth)
LABEL_TACTILE = "label_tactile"  # 1: both GelSights show contact after the lift
LABELS = (LABEL_SIM, LABEL_TACTILE)
LABEL = "label"  # a dataset item's training target: one of LABELS, as float
TRIAL_ID = "trial_id"
# Counterfactual branches (collect --branches K): which of a state's K regrasps an example
# is, and the shard row that holds its state's images (stored once per state). STATE_KEY is
# not stored: examples with equal keys share one stored state.
BRANCH = "branch"
STATE_ROW = "state_row"
STATE_KEY = "state_key"
# A training item's state: equal for the branches of one state (train.ranking.state_groups).
STATE_GROUP = "state_group"
# The privileged state (schema 5): what the simulator knows of a state and no sensor shows;
# a teacher's input (regrasp.model.teacher), never the network's.
OBJECT_POSE = (
    "object_pose_true"  # the object's frame (bounding-box centre): x, y, z (m), quat w x y z
)
OBJECT_POSE_BELIEVED = "object_pose_believed"  # the same as the robot's calibration places it
GRIPPER_POSE_TRUE = "gripper_pose_true"  # where the gripper is: x, y, z (m), yaw (rad)
PRIVILEGED_FIELDS = (OBJECT_POSE, OBJECT_POSE_BELIEVED, GRIPPER_POSE_TRUE)
OBJECT_PROPERTIES = "object_properties"  # a privileged observation's object (not stored)
SEED = "seed"
GEL = "gel"  # which gel the GelSights wore (0: the calibrated one; regrasp.sim.gelsight_noise)
KIND = "kind"  # grasp | hold | release
OBJECT_NAME = "object_name"
OBJECT_NAME_MAX_CHARS = 64  # stored as fixed-length ASCII (data.schema.STRING_FIELDS)
_OBJECT_NAME_CHARS = re.compile(r"[A-Za-z0-9_-]+")  # matched whole: no separator, no newline


def object_name_problem(name: Any) -> str | None:
    """What is wrong with ``name`` as an object's name (None: nothing): a string of 1-64
    letters, digits, ``_`` or ``-`` (object files, imported grasps and the shards alike)."""
    if not isinstance(name, str) or not _OBJECT_NAME_CHARS.fullmatch(name):
        return f"must use only letters, digits, _ and -, got {name!r}"
    if len(name) > OBJECT_NAME_MAX_CHARS:
        return f"must be at most {OBJECT_NAME_MAX_CHARS} characters, got {len(name)}"
    return None


def tactile_difference(image: Any, background: Any) -> Any:
    """Signed change of a GelSight image from its pre-contact frame, per pixel and channel:
    int16 in [-255, 255] for numpy uint8 arrays, float in [-1, 1] for torch tensors."""
    if isinstance(image, np.ndarray):
        return image.astype(np.int16) - np.asarray(background).astype(np.int16)
    return (image.float() - background.to(image.device).float()) / 255.0


def state_images(state: dict, side: str) -> tuple[Any, Any]:
    """(image, background) of one GelSight in an observation or a dataset item."""
    return state[TACTILE[side]], state[TACTILE_BACKGROUND[side]]
