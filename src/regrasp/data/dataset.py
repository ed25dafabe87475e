"""A lazy PyTorch Dataset over the shards, filters by kind and object, K-fold splits by object.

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

from regrasp.data.schema import IMAGE_FIELDS, KINDS
from regrasp.data.shards import DatasetError, list_shards, open_shard, read_index


def action_vector(action: np.ndarray, pose: np.ndarray, gripper_frame: np.ndarray) -> np.ndarray:
    """The paper's 12 numbers: motion, rotation, force change (5), pose (4), motion in the
    gripper frame (3)."""
    return np.concatenate([action, pose, gripper_frame], axis=-1).astype(np.float32)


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

    def __init__(self, root: str | Path | Iterable[str | Path], kinds: Iterable[str] = KINDS,
                 objects: Iterable[str] | None = None, label: str = "label_sim"):  # fmt: skip
        self.roots = dataset_roots(root)
        self.root = self.roots[0]
        self.kinds = tuple(kinds)
        unknown = set(self.kinds) - set(KINDS)
        if unknown:
            raise ValueError(f"unknown example kind(s) {sorted(unknown)}; known: {KINDS}")
        if label not in ("label_sim", "label_tactile"):
            raise ValueError(f"label must be label_sim or label_tactile, got {label!r}")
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
        rows, names, labels = [], [], []
        for s, shard in enumerate(self.shards):
            idx = read_index(shard)
            keep = np.isin(idx["kind"], self.kinds)
            if wanted is not None:
                keep &= np.isin(idx["object_name"], list(wanted))
            for r in np.nonzero(keep)[0]:
                rows.append((s, int(r)))
            names.extend(idx["object_name"][keep].tolist())
            labels.extend(idx[label][keep].tolist())
        self._rows = rows
        self.object_names = np.array(names)
        self.labels = np.array(labels, dtype=np.uint8)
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
        f = self._file(s)
        item: dict[str, Any] = {name: torch.from_numpy(f[name][r]) for name in IMAGE_FIELDS}
        pose, action, frame = f["pose"][r], f["action"][r], f["action_gripper_frame"][r]
        item.update(
            pose=torch.from_numpy(pose),
            action=torch.from_numpy(action),
            action_gripper_frame=torch.from_numpy(frame),
            action_vector=torch.from_numpy(action_vector(action, pose, frame)),
            force_before=torch.tensor(float(f["force_before"][r])),
            force_after=torch.tensor(float(f["force_after"][r])),
            label=torch.tensor(float(f[self.label][r])),
            kind=f["kind"][r].decode(),
            object_name=f["object_name"][r].decode(),
            trial_id=int(f["trial_id"][r]),
        )
        return item

    def trial_keys(self) -> np.ndarray:
        """A trial identifier unique across the folders: folder index * 2**32 + trial id."""
        ids = self.vectors("trial_id").astype(np.int64)
        roots = np.array([self._shard_root[s] for s, _ in self._rows], dtype=np.int64)
        return roots * (1 << 32) + ids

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


def object_folds(names: Iterable[str], k: int, seed: int = 0) -> list[list[str]]:
    """Partition object names into ``k`` folds of near-equal size (the paper's K-fold split by
    object instance), reproducibly for a seed."""
    unique = sorted(set(names))
    if k < 2 or k > len(unique):
        raise ValueError(f"need 2 <= folds <= number of objects ({len(unique)}), got {k}")
    order = np.random.default_rng(seed).permutation(len(unique))
    return [sorted(unique[j] for j in order[i::k]) for i in range(k)]


def fold_split(root: str | Path, k: int, fold: int, seed: int = 0,
               kinds: Iterable[str] = KINDS) -> tuple[GraspDataset, GraspDataset]:  # fmt: skip
    """(train, test) datasets for fold ``fold`` of ``k``: no object is in both."""
    if not 0 <= fold < k:
        raise ValueError(f"fold must be in [0, {k}), got {fold}")
    everything = GraspDataset(root, kinds)
    folds = object_folds(everything.object_names.tolist(), k, seed)
    test_objects = set(folds[fold])
    train_objects = set(everything.object_names.tolist()) - test_objects
    return GraspDataset(root, kinds, train_objects), GraspDataset(root, kinds, test_objects)
