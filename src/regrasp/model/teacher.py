"""The privileged teacher: success of a regrasp from what the simulator knows, and its action.

The network sees images; the teacher reads the state's privileged fields (``regrasp.sim.
privileged``: the object's true pose, the gripper's true pose) and the object's properties,
and scores any action of any stored state without simulating it. Its input is
``teacher_features``: the object relative to where the regrasp puts the fingers, in the
gripper's frame, with the forces and the object's mass and friction. Its model is an
ensemble of regression trees (gradient boosting, ``regrasp.train.teacher``) kept as plain
arrays, so a checkpoint holds tensors only; scikit-learn's compiled tree predictors score
them (``TreeTeacher.raw``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from regrasp import fields as F

VARIANT = "privileged"  # `regrasp train --variant privileged`
PRESET = "trees"
GRAVITY_M_S2 = 9.81

FEATURE_NAMES = (
    # the object's centre of mass and its frame's centre relative to the fingers' centre
    # after the regrasp, in that gripper's frame (x: along the pads, y: closing, z: up), m
    *(f"com_{a}_m" for a in "xyz"),
    *(f"centre_{a}_m" for a in "xyz"),
    # the object's half extent along each of those axes (the closing axis: the width held)
    *(f"extent_{a}_m" for a in "xyz"),
    # how far the fingers' centre sits inside the object along the pads and vertically
    "inside_x_m",
    "inside_z_m",
    # |cosine| between the closing axis and each of the object's axes; each axis's height
    *(f"closing_cos_{i}" for i in range(3)),
    *(f"axis_{i}_z" for i in range(3)),
    # the centre of mass relative to the fingers before the regrasp (the state as it is)
    *(f"com_now_{a}_m" for a in "xyz"),
    # the regrasp: motion in the gripper's frame (m), turn (rad), forces (N)
    *(f"move_{a}_m" for a in "xyz"),
    "turn_rad",
    "force_before_n",
    "force_after_n",
    # friction's hold against gravity: 2 mu F / (m g)
    "friction_margin",
    "gripper_z_m",
    "mass_kg",
    "friction",
    "softness",
)


@dataclass(frozen=True)
class TeacherConfig:
    """The gradient boosting's settings (scikit-learn's HistGradientBoostingClassifier)."""

    max_iter: int = 400
    learning_rate: float = 0.08
    max_leaf_nodes: int = 31
    min_samples_leaf: int = 20
    l2_regularization: float = 1.0

    def to_dict(self) -> dict:
        return asdict(self)


def _rotations(quat: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices of (N, 4) quaternions w x y z (any sign, any norm)."""
    q = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def _in_gripper(v: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """World vectors (N, 3) in the frames of gripper yaws (N,)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]], -1)


def _rows(a, width: int, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(a, dtype=np.float64).reshape(-1, width), (n, width))


def _gripper_axes(yaw: np.ndarray) -> np.ndarray:
    """The gripper's x (along the pads), y (closing) and z axes in the world, (N, 3, 3)."""
    c, s, zero = np.cos(yaw), np.sin(yaw), np.zeros(len(yaw))
    up = np.broadcast_to([0.0, 0.0, 1.0], (len(yaw), 3))
    return np.stack([np.stack([c, s, zero], -1), np.stack([-s, c, zero], -1), up], axis=1)


def teacher_features(
    object_pose: np.ndarray,
    gripper_pose: np.ndarray,
    properties: np.ndarray,
    action: np.ndarray,
    force_before_n: np.ndarray,
) -> np.ndarray:
    """(N, len(FEATURE_NAMES)) float32 features of N (state, action) pairs. ``object_pose``
    (N, 7) or (7,), ``gripper_pose`` (true, N x 4 or 4,), ``properties`` (N, 9) or (9,)
    (``sim.privileged.PROPERTY_NAMES``), ``action`` (N, 5): dx, dy, dz, dyaw in the world
    frame and the force change, ``force_before_n`` (N,) or a number; a single state is
    broadcast over the actions."""
    action = np.asarray(action, dtype=np.float64).reshape(-1, 5)
    n = len(action)
    obj, grip, props = (
        _rows(object_pose, 7, n),
        _rows(gripper_pose, 4, n),
        _rows(properties, 9, n),
    )
    force0 = _rows(force_before_n, 1, n)[:, 0]
    rot = _rotations(obj[:, 3:])
    half, com_local = props[:, 0:3], props[:, 6:9]
    com = obj[:, :3] + np.einsum("nij,nj->ni", rot, com_local)
    target = grip + action[:, :4]
    yaw = target[:, 3]
    rel_com = _in_gripper(com - target[:, :3], yaw)
    rel_centre = _in_gripper(obj[:, :3] - target[:, :3], yaw)
    cos = np.abs(np.einsum("naj,nji->nai", _gripper_axes(yaw), rot))  # |gripper a . object i|
    extent = np.einsum("nai,ni->na", cos, half)
    force1 = force0 + action[:, 4]
    mass = np.maximum(props[:, 3], 1e-6)
    margin = 2.0 * props[:, 4] * force1 / (mass * GRAVITY_M_S2)
    com_now = _in_gripper(com - grip[:, :3], grip[:, 3])
    move = _in_gripper(action[:, :3], grip[:, 3])
    out = np.column_stack(
        [
            rel_com,
            rel_centre,
            extent,
            extent[:, 0] - np.abs(rel_centre[:, 0]),
            extent[:, 2] - np.abs(rel_centre[:, 2]),
            cos[:, 1, :],
            rot[:, 2, :],
            com_now,
            move,
            action[:, 3],
            force0,
            force1,
            margin,
            target[:, 2],
            props[:, 3],
            props[:, 4],
            props[:, 5],
        ]
    )
    return out.astype(np.float32)


# The trees' arrays, as stored (every tree's nodes one after another).
NODE_ARRAYS = ("feature", "threshold", "left", "right", "value", "is_leaf", "missing_left")


class TreeTeacher:
    """A trained teacher: boosted trees over ``teacher_features``; ``probability`` is
    sigmoid(baseline + the trees' leaf values)."""

    def __init__(self, arrays: dict[str, np.ndarray], roots: np.ndarray, baseline: float):
        self.a = {k: np.asarray(arrays[k]) for k in NODE_ARRAYS}
        self.roots, self.baseline = np.asarray(roots, dtype=np.int64), float(baseline)
        self.depth = _max_depth(self.a, self.roots)
        self._predictors = None

    def raw(self, x: np.ndarray) -> np.ndarray:
        """The trees' summed log-odds of success for features ``x`` (N, D), one thread."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        none = np.zeros((0, 8), dtype=np.uint32)  # no categorical feature
        index = np.zeros(x.shape[1], dtype=np.uint32)
        out = np.full(len(x), self.baseline)
        for tree in self._trees():
            out += tree.predict(x, none, index, 1)
        return out

    def _trees(self) -> list:
        """scikit-learn's compiled tree predictors (its pinned version) of the stored arrays,
        built once: a decision's 5,000 candidates in milliseconds."""
        if getattr(self, "_predictors", None) is None:
            from sklearn.ensemble._hist_gradient_boosting.common import PREDICTOR_RECORD_DTYPE
            from sklearn.ensemble._hist_gradient_boosting.predictor import TreePredictor

            a, ends = self.a, [*self.roots[1:], len(self.a["value"])]
            trees, empty = [], np.zeros((0, 8), dtype=np.uint32)
            for start, end in zip(self.roots, ends, strict=True):
                nodes = np.zeros(end - start, dtype=PREDICTOR_RECORD_DTYPE)
                leaf = a["is_leaf"][start:end] == 1
                nodes["value"] = a["value"][start:end]
                nodes["feature_idx"] = a["feature"][start:end]
                nodes["num_threshold"] = a["threshold"][start:end]
                nodes["missing_go_to_left"] = a["missing_left"][start:end]
                nodes["left"] = np.where(leaf, 0, a["left"][start:end] - start)
                nodes["right"] = np.where(leaf, 0, a["right"][start:end] - start)
                nodes["is_leaf"] = a["is_leaf"][start:end]
                trees.append(TreePredictor(nodes, empty, empty))
            self._predictors = trees
        return self._predictors

    def probability(self, x: np.ndarray) -> np.ndarray:
        return 1.0 / (1.0 + np.exp(-self.raw(x)))

    def state(self) -> dict:
        """Its arrays as a checkpoint's ``model`` entry (tensors only)."""
        import torch

        out = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in self.a.items()}
        out["roots"] = torch.from_numpy(self.roots)
        out["baseline"] = torch.tensor(self.baseline, dtype=torch.float64)
        return out

    @classmethod
    def from_sklearn(cls, clf) -> TreeTeacher:
        """The trees of a fitted binary ``HistGradientBoostingClassifier`` (numeric splits)."""
        parts: dict[str, list] = {k: [] for k in NODE_ARRAYS}
        roots, offset = [], 0
        for (tree,) in clf._predictors:  # one tree per iteration for two classes
            nodes = tree.nodes
            if nodes["is_categorical"].any():
                raise ValueError("the teacher's trees split numeric features only")
            roots.append(offset)
            parts["feature"].append(nodes["feature_idx"].astype(np.int64))
            thr = np.nan_to_num(nodes["num_threshold"].astype(np.float64), posinf=1e300)
            parts["threshold"].append(np.where(nodes["is_leaf"] == 1, 0.0, thr))
            parts["left"].append(nodes["left"].astype(np.int64) + offset)
            parts["right"].append(nodes["right"].astype(np.int64) + offset)
            parts["value"].append(nodes["value"].astype(np.float64))
            parts["is_leaf"].append(nodes["is_leaf"].astype(np.uint8))
            parts["missing_left"].append(nodes["missing_go_to_left"].astype(np.uint8))
            offset += len(nodes)
        arrays = {k: np.concatenate(v) for k, v in parts.items()}
        baseline = float(np.asarray(clf._baseline_prediction).reshape(-1)[0])
        return cls(arrays, np.asarray(roots), baseline)

    @classmethod
    def from_state(cls, state: dict) -> TreeTeacher:
        arrays = {k: state[k].numpy() for k in NODE_ARRAYS}
        return cls(arrays, state["roots"].numpy(), float(state["baseline"]))


def _max_depth(a: dict[str, np.ndarray], roots: np.ndarray) -> int:
    """The deepest leaf's depth over all trees (the traversal's step count)."""
    depth, frontier = 0, roots
    while True:
        inner = frontier[a["is_leaf"][frontier] == 0]
        if inner.size == 0:
            return depth
        frontier, depth = np.concatenate([a["left"][inner], a["right"][inner]]), depth + 1


def score_actions(
    teacher: TreeTeacher, privileged: dict, actions: np.ndarray, force_n
) -> np.ndarray:
    """The teacher's success probability of each action (N, 5) from one privileged state or
    observation (``sim.privileged.privileged_observation``: its true poses and properties)."""
    x = teacher_features(
        privileged[F.OBJECT_POSE],
        privileged[F.GRIPPER_POSE_TRUE],
        privileged[F.OBJECT_PROPERTIES],
        actions,
        force_n,
    )
    return teacher.probability(x)
