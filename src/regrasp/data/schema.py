"""The dataset's schema (documented in docs/dataset.md). Bump SCHEMA_VERSION on any change.

Field names are ``regrasp.fields``'; this module adds their stored types and shapes.
"""

from __future__ import annotations

import numpy as np

from regrasp import fields as F
from regrasp.fields import IMAGE_FIELDS

SCHEMA_VERSION = 2  # 2: the gel field; GelSight frames carry sensor noise
KINDS = ("grasp", "hold", "release")
__all__ = ["ALL_FIELDS", "IMAGE_FIELDS", "KINDS", "SCHEMA_VERSION", "STRING_FIELDS",
           "VECTOR_FIELDS"]  # fmt: skip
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
