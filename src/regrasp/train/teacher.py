"""`regrasp train DATA --variant privileged`: the teacher, boosted trees on the privileged
state (``regrasp.model.teacher``), validated on the same object fold as the network.

It trains on every example with an action (grasp, hold, release) of the training split and
reports, on the validation objects, what the network's metrics report (accuracy against
chance, ROC-AUC, within-state AUC) and the regret of choosing among a state's labelled
regrasps by its score: the first choice's hold rate against the best of them and a random
one.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from regrasp import fields as F
from regrasp import fileio
from regrasp.data.dataset import GraspDataset, dataset_roots
from regrasp.data.schema import SCHEMA_VERSION
from regrasp.data.shards import COLLECTION_FILE, DatasetError, dataset_fingerprint, read_collection
from regrasp.data.splits import split_rows
from regrasp.errors import ConfigError
from regrasp.model.checkpoint import CHECKPOINT_FILE, save_teacher
from regrasp.model.teacher import TeacherConfig, TreeTeacher, teacher_features
from regrasp.sim.objects import BUILTIN_SETS, ObjectSpec, load_object_set
from regrasp.sim.privileged import object_properties
from regrasp.train.config import TrainConfig
from regrasp.train.metrics import accuracy, roc_auc
from regrasp.train.ranking import GROUPED_KINDS, state_groups, within_state_auc
from regrasp.train.setup import data_schema_version, data_sim_config

ACTION_KINDS = ("grasp", "hold", "release")


def data_objects(roots: list[Path]) -> dict[str, ObjectSpec]:
    """The objects each data folder was collected on, by name, from its collection metadata
    (a built-in set by name, else the file it names), checked against the recorded hash."""
    out: dict[str, ObjectSpec] = {}
    for root in roots:
        meta = read_collection(root)
        name = meta.get("collect_config", {}).get("objects", "")
        source = name if name in BUILTIN_SETS else meta.get("objects_source", "")
        objects = load_object_set(source)
        if objects.content_sha256 != meta.get("objects_sha256"):
            raise DatasetError(
                f"{root / COLLECTION_FILE}: its object set {source} has changed since the "
                "collection (the teacher needs the objects the data were made with)"
            )
        out.update({o.name: o for o in objects.objects})
    return out


def privileged_features(ds: GraspDataset, objects: dict[str, ObjectSpec]) -> np.ndarray:
    """``teacher_features`` of every row of ``ds`` (its stored privileged state)."""
    props = {name: object_properties(spec) for name, spec in objects.items()}
    return teacher_features(
        ds.vectors(F.OBJECT_POSE),
        ds.vectors(F.GRIPPER_POSE_TRUE),
        np.stack([props[n] for n in ds.object_names]),
        ds.vectors(F.ACTION),
        ds.vectors(F.FORCE_BEFORE),
    )


def check_privileged(roots: list[Path]) -> None:
    """Refuse data without the privileged state (schema 5), naming the folder."""
    for root in roots:
        version = int(read_collection(root).get("schema_version", 3))
        if version < SCHEMA_VERSION:
            raise ConfigError(
                "variant",
                f"privileged needs each state's privileged fields (schema {SCHEMA_VERSION}); "
                f"{root} is schema {version} (collect it with --branches K >= 2)",
            )


def choice_regret(scores: np.ndarray, labels: np.ndarray, groups: np.ndarray) -> dict:
    """Over states with at least two labelled regrasps: how often the highest-scored one
    holds, the best of them (any holds) and a random one (the mean); regret = best - first."""
    first, best, rand, states = 0.0, 0.0, 0.0, 0
    order = np.argsort(groups, kind="stable")
    _, starts = np.unique(groups[order], return_index=True)
    for rows in np.split(order, starts[1:]):
        if len(rows) < 2:
            continue
        states += 1
        first += float(labels[rows][np.argmax(scores[rows])])
        best += float(labels[rows].max())
        rand += float(labels[rows].mean())
    if not states:
        return {"states": 0}
    out = {"states": states, "first_choice": first / states, "best": best / states}
    out.update(random=rand / states, regret=(best - first) / states)
    return out


def evaluate_scores(probs: np.ndarray, labels: np.ndarray, ds: GraspDataset) -> dict[str, Any]:
    """The validation figures of scores ``probs`` of the rows of ``ds``."""
    groups = state_groups(ds)
    within, pairs = within_state_auc(probs, labels, groups)
    grouped = np.isin(ds.row_kinds, GROUPED_KINDS[:1])  # a state's branches: its grasp rows
    return {
        "val_examples": int(len(labels)),
        "val_accuracy": accuracy(probs, labels),
        "chance": float(max(labels.mean(), 1 - labels.mean())),
        "val_auc": roc_auc(probs, labels),
        "val_within_state_auc": within,
        "val_within_state_pairs": pairs,
        "val_choice": choice_regret(probs[grouped], labels[grouped], groups[grouped]),
    }


def train_teacher(
    data,
    out: str | Path,
    cfg: TeacherConfig | None = None,
    folds=None,
    fold=None,
    seed: int = 0,
    replace: bool = False,
) -> dict[str, Any]:
    """Fit the teacher on ``data`` (fold ``fold`` of ``folds`` held out, as the network's
    splits are made) and write checkpoint.pt, config.json and metrics.json into ``out``
    (``replace``: over a checkpoint there, as a stage redone after a kill does)."""
    from sklearn.ensemble import HistGradientBoostingClassifier

    cfg, roots, out = cfg or TeacherConfig(), dataset_roots(data), Path(out)
    if (out / CHECKPOINT_FILE).exists() and not replace:
        raise ConfigError("out", f"{out / CHECKPOINT_FILE} exists; train into a new folder")
    check_privileged(roots)
    ds = GraspDataset(roots, ACTION_KINDS)
    split = TrainConfig()
    masks = split_rows(ds, seed, split.calib_fraction, split.val_fraction, folds, fold)
    fit_rows = np.nonzero(masks["train"] | masks["calib"])[0]  # trees need no calibration set
    val_rows = np.nonzero(masks["val"])[0]
    x = privileged_features(ds, data_objects(roots))
    y = ds.labels.astype(np.int64)
    started = time.perf_counter()
    clf = HistGradientBoostingClassifier(**cfg.to_dict(), random_state=seed, early_stopping=False)
    clf.fit(x[fit_rows], y[fit_rows])
    fit_s = time.perf_counter() - started
    teacher = TreeTeacher.from_sklearn(clf)
    metrics: dict[str, Any] = {"variant": "privileged", "train_examples": int(len(fit_rows))}
    if len(val_rows):
        probs = teacher.probability(x[val_rows])
        metrics.update(evaluate_scores(probs, y[val_rows], ds.subset(val_rows)))
    metrics["fit_seconds"] = round(fit_s, 1)
    out.mkdir(parents=True, exist_ok=True)
    config = {"variant": "privileged", "data": [str(r) for r in roots], "folds": folds}
    config.update(fold=fold, seed=seed, teacher=cfg.to_dict())
    fileio.write_text(out / "config.json", json.dumps(config, indent=2))
    save_teacher(
        out / CHECKPOINT_FILE,
        teacher,
        cfg,
        dataset=dataset_fingerprint(roots),
        sim_config=data_sim_config(roots),
        schema_version=data_schema_version(roots),
        extra={"metrics": metrics, "held_out": sorted(set(ds.object_names[val_rows]))},
    )
    fileio.write_text(out / "metrics.json", json.dumps(metrics, indent=2))
    return metrics
