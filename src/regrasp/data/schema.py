"""The dataset's schema (documented in docs/dataset.md). Bump SCHEMA_VERSION on any change.

Field names are ``regrasp.fields``'; this module adds their stored types and shapes.
"""

from __future__ import annotations

import numpy as np

from regrasp import fields as F
from regrasp.fields import IMAGE_FIELDS

# 2: the gel field; GelSight frames carry sensor noise. 3: the kind "evaluate" (a recorded
# real grasp judged as it is: no action, its pose and forces unknown, stored as NaN).
# 4: counterfactual branches (BRANCH_FIELDS): K regrasps per state, the state's images
# stored once. A shard without branches is still written as version 3, byte for byte.
# 5: a branched shard with each state's privileged fields (PRIVILEGED_FIELDS), as the
# simulator's collections write them; version 4 (without) still reads.
SCHEMA_VERSION = 5
BRANCHED_SCHEMA_VERSION = 4
UNBRANCHED_SCHEMA_VERSION = 3
READABLE_SCHEMA_VERSIONS = (2, 3, 4, 5)  # a version-2 shard is a version-3 shard without "evaluate"
# grasp, hold, release: the three examples of a collection trial (docs/dataset.md);
# evaluate: the one example of an imported real grasp (regrasp.collect.fos).
KINDS = ("grasp", "hold", "release", "evaluate")
TRIAL_KINDS = ("grasp", "evaluate")  # the example that carries its trial's outcome, one each
NO_ACTION_KINDS = ("evaluate",)  # examples without an action or a pose: no-action models only
UNKNOWN = -1  # seed and gel of an example recorded on a real robot
# What a calibration split holds out of the training set (data.splits.split_rows).
__all__ = [
    "ALL_FIELDS",
    "IMAGE_FIELDS",
    "KINDS",
    "NO_ACTION_KINDS",
    "READABLE_SCHEMA_VERSIONS",
    "SCHEMA_VERSION",
    "STRING_FIELDS",
    "TRIAL_KINDS",
    "UNKNOWN",
    "VECTOR_FIELDS",
    "BRANCH_FIELDS",
    "BRANCHED_SCHEMA_VERSION",
    "PRIVILEGED_FIELDS",
    "UNBRANCHED_SCHEMA_VERSION",
]
# name -> (dtype, per-example shape); images are uint8 H x W x 3 of the sensors' config.
VECTOR_FIELDS: dict[str, tuple[type, tuple[int, ...]]] = {
    F.POSE: (np.float32, (4,)),
    F.ACTION: (np.float32, (5,)),
    F.ACTION_GRIPPER_FRAME: (np.float32, (3,)),
    F.FORCE_BEFORE: (np.float32, ()),
    F.FORCE_AFTER: (np.float32, ()),
    F.LABEL_SIM: (np.uint8, ()),
    F.LABEL_TACTILE: (np.uint8, ()),
    F.TRIAL_ID: (np.int64, ()),
    F.SEED: (np.int64, ()),
    F.GEL: (np.int32, ()),
}
STRING_FIELDS = {F.KIND: 8, F.OBJECT_NAME: F.OBJECT_NAME_MAX_CHARS}  # fixed-length ASCII
ALL_FIELDS = IMAGE_FIELDS + tuple(VECTOR_FIELDS) + tuple(STRING_FIELDS)
# Version 4 only: the regrasp's index among its state's branches, and the row whose images
# are its state's (its own, or the first row of that state in the shard).
BRANCH_FIELDS: dict[str, tuple[type, tuple[int, ...]]] = {
    F.BRANCH: (np.int32, ()),
    F.STATE_ROW: (np.int64, ()),
}
# Version 5 only: the privileged state (fields.PRIVILEGED_FIELDS, regrasp.sim.privileged).
PRIVILEGED_FIELDS: dict[str, tuple[type, tuple[int, ...]]] = {
    F.OBJECT_POSE: (np.float32, (7,)),
    F.OBJECT_POSE_BELIEVED: (np.float32, (7,)),
    F.GRIPPER_POSE_TRUE: (np.float32, (4,)),
}


def schema_version(branched: bool, privileged: bool) -> int:
    """The version a shard is written as: 3 without branches, else 5 with the privileged
    fields and 4 without."""
    if not branched:
        return UNBRANCHED_SCHEMA_VERSION
    return SCHEMA_VERSION if privileged else BRANCHED_SCHEMA_VERSION
