"""A lazy PyTorch Dataset over the shards of one folder or several, filtered by kind and object.

Each DataLoader worker opens its own file handles on first use (HDF5 handles must not cross
a fork); images stay uint8 until the model converts them.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from regrasp import fields as F
from regrasp.data.schema import IMAGE_FIELDS, KINDS, NO_ACTION_KINDS
from regrasp.data.shards import DatasetError, list_shards, open_shard, read_index, state_row_of
from regrasp.errors import ConfigError
from regrasp.sim.episode import gripper_frame_motion

# The columns of ``action_vector``'s 13 numbers.
POSE_COLUMNS = slice(5, 9)  # the state's gripper pose: x, y, z (m), yaw (rad)
YAW_COLUMN = POSE_COLUMNS.stop - 1
GRIPPER_FRAME_COLUMNS = slice(9, 12)  # the motion in the state's gripper frame (m)
TARGET_FORCE_COLUMN = 12  # the commanded force (N)


def action_vector(
    action: np.ndarray, pose: np.ndarray, gripper_frame: np.ndarray, force_after_n: np.ndarray
) -> np.ndarray:
    """13 numbers: the paper's 12 (motion, rotation, force change (5), pose (4), motion in the
    gripper frame (3)), then the regrasp's commanded force (N), which only a model with
    ``use_target_force`` reads (``TARGET_FORCE_COLUMN``)."""
    force = np.asarray(force_after_n, dtype=np.float64)[..., None]
    return np.concatenate([action, pose, gripper_frame, force], axis=-1).astype(np.float32)


def action_vectors(candidates: np.ndarray, pose: np.ndarray, force_now_n: float) -> np.ndarray:
    """(N, 13) float32 ``action_vector``s of candidates (N, 5: dx, dy, dz [m, world frame],
    dyaw [rad], the new absolute force [N]) from one state's ``pose`` and force: motion and
    rotation, force change, the pose, motion in the gripper frame, the commanded force."""
    c = np.asarray(candidates, dtype=np.float64)
    frame = gripper_frame_motion(c[:, :3], float(pose[3]))
    poses = np.broadcast_to(np.asarray(pose, float), (len(c), 4))
    action = np.concatenate([c[:, :4], (c[:, 4] - force_now_n)[:, None]], axis=1)
    return action_vector(action, poses, frame, c[:, 4])


def dataset_roots(root: str | Path | Iterable[str | Path]) -> list[Path]:
    """One folder or several, checked: each must exist, none twice."""
    roots = [Path(root)] if isinstance(root, str | Path) else [Path(r) for r in root]
    if not roots:
        raise DatasetError("no dataset folder given")
    for r in roots:
        if not r.is_dir():
            raise DatasetError(f"{r}: no such dataset folder")
    if len({r.resolve() for r in roots}) != len(roots):
        raise DatasetError(f"a dataset folder is given twice: {[str(r) for r in roots]}")
    return roots


class GraspDataset(torch.utils.data.Dataset):
    """Examples of one dataset folder or several (say, the first round and an on-policy
    round). ``kinds`` and ``objects`` filter; ``label`` picks the simulator's (``label_sim``)
    or the tactile detector's (``label_tactile``) outcome."""

    def __init__(
        self,
        root: str | Path | Iterable[str | Path],
        kinds: Iterable[str] = KINDS,
        objects: Iterable[str] | None = None,
        label: str = F.LABEL_SIM,
        privileged: bool = False,
    ):
        """``privileged``: every item carries its state's privileged fields too (schema-5
        shards only: a student's teacher reads them)."""
        self.roots = dataset_roots(root)
        self.privileged = privileged
        self.root = self.roots[0]
        self.kinds = tuple(kinds)
        unknown = set(self.kinds) - set(KINDS)
        if unknown:
            raise ConfigError("kinds", f"has unknown kind(s) {sorted(unknown)}; known: {KINDS}")
        if label not in F.LABELS:
            raise ConfigError("label", f"must be one of {F.LABELS}, got {label!r}")
        self.label = label
        self.shards, shard_root = [], []
        for k, r in enumerate(self.roots):
            found = list_shards(r)
            if not found:
                raise DatasetError(f"{r}: no finalized shard-*.h5 files")
            self.shards += found
            shard_root += [k] * len(found)
        self._shard_root = shard_root
        wanted = None if objects is None else set(objects)
        rows, names, labels, kinds = [], [], [], []
        for s, shard in enumerate(self.shards):
            idx = read_index(shard)
            keep = np.isin(idx[F.KIND], self.kinds)
            if wanted is not None:
                keep &= np.isin(idx[F.OBJECT_NAME], list(wanted))
            for r in np.nonzero(keep)[0]:
                rows.append((s, int(r)))
            names.extend(idx[F.OBJECT_NAME][keep].tolist())
            labels.extend(idx[label][keep].tolist())
            kinds.extend(idx[F.KIND][keep].tolist())
        self._rows = rows
        self.object_names = np.array(names)
        self.labels = np.array(labels, dtype=np.uint8)
        self.row_kinds = np.array(kinds, dtype=str)  # each row's kind (schema.KINDS)
        self._files: dict[int, Any] = {}
        self._pid = os.getpid()

    def __len__(self) -> int:
        return len(self._rows)

    def _file(self, s: int):
        if self._pid != os.getpid():  # a forked DataLoader worker: never reuse the parent's
            self._files, self._pid = {}, os.getpid()
        if s not in self._files:
            self._files[s] = open_shard(self.shards[s])
        return self._files[s]

    def __getitem__(self, i: int) -> dict[str, Any]:
        s, r = self._rows[i]
        try:
            return self._read(self._file(s), r)
        except OSError as exc:  # a corrupt chunk fails inside HDF5's filters, naming no file
            raise DatasetError(
                f"{self.shards[s]}: row {r} is unreadable ({exc}); `regrasp "
                "dataset verify` names every broken shard"
            ) from exc

    def _read(self, f, r: int) -> dict[str, Any]:
        at = state_row_of(f, r)  # a branch's state images are stored once, at its first row
        item: dict[str, Any] = {name: torch.from_numpy(f[name][at]) for name in IMAGE_FIELDS}
        pose, action, frame = f[F.POSE][r], f[F.ACTION][r], f[F.ACTION_GRIPPER_FRAME][r]
        item[F.POSE] = torch.from_numpy(pose)
        item[F.ACTION] = torch.from_numpy(action)
        item[F.ACTION_GRIPPER_FRAME] = torch.from_numpy(frame)
        item[F.ACTION_VECTOR] = torch.from_numpy(
            action_vector(action, pose, frame, f[F.FORCE_AFTER][r])
        )
        for name in (F.FORCE_BEFORE, F.FORCE_AFTER):
            item[name] = torch.tensor(float(f[name][r]))
        item[F.LABEL] = torch.tensor(float(f[self.label][r]))
        item[F.KIND] = f[F.KIND][r].decode()
        item[F.OBJECT_NAME] = f[F.OBJECT_NAME][r].decode()
        item[F.TRIAL_ID] = int(f[F.TRIAL_ID][r])
        item[F.BRANCH] = int(f[F.BRANCH][r]) if F.BRANCH in f else 0
        for name in F.PRIVILEGED_FIELDS if getattr(self, "privileged", False) else ():
            if name not in f:
                raise DatasetError(f"{f.filename}: no {name} (a schema-5 shard has it)")
            item[name] = torch.from_numpy(f[name][r])
        return item

    def has_actions(self) -> bool:
        """False when some row is of a kind without an action or a pose (an imported real
        grasp, ``schema.NO_ACTION_KINDS``): only no-action models can learn from it."""
        return not np.isin(self.row_kinds, NO_ACTION_KINDS).any()

    def folder_index(self) -> np.ndarray:
        """Each row's folder: its index in ``roots``."""
        return np.array([self._shard_root[s] for s, _ in self._rows], dtype=np.int64)

    def trial_keys(self) -> np.ndarray:
        """A trial identifier unique across the folders: folder index * 2**32 + trial id."""
        ids = self.vectors(F.TRIAL_ID).astype(np.int64)
        return self.folder_index() * (1 << 32) + ids

    def vectors(self, name: str) -> np.ndarray:
        """One small per-example field (e.g. ``action``, ``trial_id``) for every row, in order."""
        columns: dict[int, np.ndarray] = {}  # one read of the field per shard
        for s, _ in self._rows:
            if s not in columns:
                columns[s] = self._file(s)[name][:]
        return np.asarray([columns[s][r] for s, r in self._rows])

    def subset(self, rows: np.ndarray) -> GraspDataset:
        """A view on some of this dataset's rows (shares nothing mutable)."""
        view = object.__new__(GraspDataset)
        view.__dict__.update(self.__getstate__())
        view._rows = [self._rows[i] for i in rows]
        view.object_names = self.object_names[rows]
        view.labels = self.labels[rows]
        view.row_kinds = self.row_kinds[rows]
        view._files, view._pid = {}, os.getpid()
        return view

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_files"] = {}  # open HDF5 handles do not pickle; each process opens its own
        return state

    def close(self) -> None:
        for f in self._files.values():
            f.close()
        self._files = {}
