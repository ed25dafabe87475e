"""The dataset's schema (documented in docs/dataset.md). Bump SCHEMA_VERSION on any change."""

from __future__ import annotations

import numpy as np

SCHEMA_VERSION = 1
KINDS = ("grasp", "hold", "release")
IMAGE_FIELDS = ("rgb", "tactile_left", "tactile_right", "tactile_left_background",
                "tactile_right_background")  # fmt: skip
# name -> (dtype, per-example shape); None means the shape comes from the images' config.
VECTOR_FIELDS: dict[str, tuple[type, tuple[int, ...]]] = {
    "pose": (np.float32, (4,)),  # x, y, z (m), yaw (rad) of the state
    "action": (np.float32, (5,)),  # dx, dy, dz (m), dyaw (rad), force change (N)
    "action_gripper_frame": (np.float32, (3,)),  # dx, dy, dz in the state's gripper frame (m)
    "force_before": (np.float32, ()),  # N, the state's grasp force
    "force_after": (np.float32, ()),  # N, the force of the regrasp
    "label_sim": (np.uint8, ()),  # 1: still held after 4 s (simulator's ground truth)
    "label_tactile": (np.uint8, ()),  # 1: both GelSights show contact after the lift
    "trial_id": (np.int64, ()),
    "seed": (np.int64, ()),
}
STRING_FIELDS = {"kind": 8, "object_name": 64}  # fixed-length ASCII
ALL_FIELDS = IMAGE_FIELDS + tuple(VECTOR_FIELDS) + tuple(STRING_FIELDS)
