"""Train / calibration / validation splits, by trial (a trial's examples never straddle two
splits) or by object (the paper's K-fold split), saved by trial key beside a model.

Trial keys are ``GraspDataset.trial_keys()``: unique across the folders of one dataset list,
so a saved split names exactly the trials it held whatever later reads it.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from regrasp import fileio
from regrasp.data.dataset import GraspDataset
from regrasp.errors import ConfigError, RegraspError

SPLIT_NAMES = ("train", "calib", "val")
SPLITS_FILE = "splits.json"


def object_folds(names: Iterable[str], k: int, seed: int = 0) -> list[list[str]]:
    """Partition object names into ``k`` folds of near-equal size (the paper's K-fold split by
    object instance), reproducibly for a seed."""
    unique = sorted(set(names))
    if k < 2 or k > len(unique):
        raise ConfigError(
            "folds", f"must be within [2, number of objects ({len(unique)})], got {k}"
        )
    order = np.random.default_rng(seed).permutation(len(unique))
    return [sorted(unique[j] for j in order[i::k]) for i in range(k)]


def split_trials(
    trial_keys: np.ndarray, fraction: float, seed: int, salt: int, among: np.ndarray | None = None
) -> np.ndarray:
    """Boolean mask of rows whose trial falls in a reproducible random ``fraction`` of the
    trials (of those in rows ``among``, when given); at least one trial."""
    unique = np.unique(trial_keys if among is None else trial_keys[among])
    rng = np.random.default_rng([seed, salt])
    chosen = set(unique[rng.random(len(unique)) < fraction].tolist())
    if not chosen and len(unique) > 1:
        chosen = {int(unique[rng.integers(len(unique))])}
    return np.isin(trial_keys, list(chosen))


def split_rows(
    ds: GraspDataset,
    seed: int,
    calib_fraction: float,
    val_fraction: float,
    folds: int | None = None,
    fold: int | None = None,
) -> dict[str, np.ndarray]:
    """Row masks of ``SPLIT_NAMES``: validation is fold ``fold`` of ``folds`` by object when
    folds are given, else ``val_fraction`` of the trials; calibration is ``calib_fraction`` of
    the remaining trials; the rest is training."""
    trials = ds.trial_keys()
    if folds:
        if fold is None or not 0 <= fold < folds:
            raise ConfigError("fold", f"must be within [0, {folds}) with {folds} folds")
        is_val = np.isin(ds.object_names, object_folds(ds.object_names.tolist(), folds, seed)[fold])
    else:
        is_val = split_trials(trials, val_fraction, seed, salt=1)
    is_calib = ~is_val & split_trials(trials, calib_fraction, seed, salt=2, among=~is_val)
    masks = {"train": ~is_val & ~is_calib, "calib": is_calib, "val": is_val}
    if not all(m.any() for m in masks.values()):
        where = ", ".join(map(str, ds.roots))
        raise RegraspError(
            f"{where}: too few trials to split into train, calibration and "
            f"validation ({len(np.unique(trials))} trials)"
        )
    return masks


def bootstrap_member(
    ds: GraspDataset, masks: dict[str, np.ndarray], seed: int, member: int
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Ensemble member ``member``'s share of a split: its training rows (indices, repeated)
    are those of a bootstrap sample of the training objects -- as many draws as objects,
    with replacement, an object drawn twice contributes its rows twice -- and its
    calibration mask adds the training objects it never drew (out of bag: unseen by it, as
    the validation objects are) to the calibration split."""
    names, train = ds.object_names, masks["train"]
    objects = np.unique(names[train])
    drawn = np.random.default_rng([seed, 5, member]).choice(objects, size=len(objects))
    rows = np.concatenate([np.nonzero(train & (names == o))[0] for o in drawn])
    out_of_bag = train & ~np.isin(names, drawn)
    return rows, {
        **masks,
        "train": train & np.isin(names, drawn),
        "calib": masks["calib"] | out_of_bag,
    }


def subsets(ds: GraspDataset, masks: dict[str, np.ndarray]) -> dict[str, GraspDataset]:
    return {name: ds.subset(np.nonzero(m)[0]) for name, m in masks.items()}


def member_subsets(
    ds: GraspDataset, masks: dict[str, np.ndarray], seed: int, member: int
) -> tuple[dict[str, np.ndarray], dict[str, GraspDataset]]:
    """(masks, datasets) of a single model (``member`` -1) or of ensemble member
    ``member`` (``bootstrap_member``: its training rows repeated as drawn)."""
    if member < 0:
        return masks, subsets(ds, masks)
    rows, masks = bootstrap_member(ds, masks, seed, member)
    return masks, {**subsets(ds, masks), "train": ds.subset(rows)}


def save_splits(folder: Path, ds: GraspDataset, masks: dict[str, np.ndarray]) -> Path:
    """Write the trial keys of each split (and the dataset folders they refer to)."""
    keys = ds.trial_keys()
    split_keys = {name: np.unique(keys[m]).tolist() for name, m in masks.items()}
    payload = {"data": [str(r) for r in ds.roots], "trial_keys": split_keys}
    path = Path(folder) / SPLITS_FILE
    fileio.write_text(path, json.dumps(payload))
    return path


def _saved_splits(folder: Path) -> dict:
    """``folder``'s splits.json: the dataset folders and each split's trial keys."""
    path = Path(folder) / SPLITS_FILE
    if not path.is_file():
        raise RegraspError(f"{path}: no saved splits (written by `regrasp train`)")
    return json.loads(path.read_text())


def load_split(
    folder: Path, name: str, ds: GraspDataset, other_folders: bool = False
) -> GraspDataset:
    """The rows of ``ds`` (opened on the same folders) in the saved split ``name``. With
    ``other_folders``, ``ds`` may open other folders holding the same trials in the same
    order (a collection run again with other settings that leave its trials, e.g. `collect
    --object-colour`): the split's trials of those."""
    saved = _saved_splits(folder)
    if not other_folders and saved["data"] != [str(r) for r in ds.roots]:
        raise RegraspError(
            f"{Path(folder) / SPLITS_FILE}: the splits refer to {saved['data']}, not "
            f"{[str(r) for r in ds.roots]}"
        )
    rows = np.nonzero(np.isin(ds.trial_keys(), saved["trial_keys"][name]))[0]
    return ds.subset(rows)


def held_out_objects(folder: Path) -> list[str]:
    """The objects (sorted) of the validation split saved in a model folder, when training
    split by object (``train --folds``): objects its training and calibration never saw, on
    which a policy built on it can be evaluated without touching a test set."""
    saved = _saved_splits(folder)
    ds = GraspDataset(saved["data"])
    keys, objects = ds.trial_keys(), ds.object_names
    names = {n: set(objects[np.isin(keys, saved["trial_keys"][n])].tolist()) for n in SPLIT_NAMES}
    shared = names["val"] & (names["train"] | names["calib"])
    if shared:
        raise RegraspError(
            f"{folder}: its validation split was drawn by trial, not by object (train --folds): "
            f"{len(shared)} of its objects were also trained on"
        )
    return sorted(names["val"])
