"""An ensemble of K models for a planner that does not fool itself (``plan.objectives``:
pessimistic) or whose mean cancels its members' own slopes. Member i is an ordinary training
run under ``out/member{i}`` (resumable) with ``TrainConfig.bootstrap = i``. With
``ensemble_sample`` "bootstrap" it trains on a bootstrap sample of the training objects, from
its own initialisation, and fits its Platt scaling on the calibration split plus the
training objects it never drew -- objects it never saw, as the validation objects are. With
"all" it trains and calibrates on the single model's splits from its own initialisation;
with "seeds" also with its own batch order and random crops (``TrainConfig.draw_seed``: a
retraining of the same splits). Member 0 is then the single model, weight for weight, so a
trained model copied to ``out/member0`` is reused as it is. The validation split (objects
held out by the fold) is the same for all. ``out/checkpoint.pt`` holds all members;
``out/metrics.json`` the ensemble's validation metrics (the mean of the members' calibrated
probabilities) beside each member's.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from regrasp import fileio
from regrasp.data.dataset import GraspDataset, dataset_roots
from regrasp.data.shards import dataset_fingerprint
from regrasp.data.splits import load_split
from regrasp.errors import ConfigError
from regrasp.model.checkpoint import CHECKPOINT_FILE, load_checkpoint, save_ensemble
from regrasp.model.checkpoint import model_from_checkpoint as load_model
from regrasp.train.batching import maybe_cached, predict_logits
from regrasp.train.config import TrainConfig
from regrasp.train.loop import train
from regrasp.train.metrics import (
    accuracy,
    expected_calibration_error,
    platt_scaled,
    reliability_diagram,
    roc_auc,
    sigmoid,
)
from regrasp.train.ranking import state_groups, within_state_auc

MEMBER_DIR = "member{}"


def train_ensemble(
    data,
    out: str | Path,
    variant: str,
    preset: str,
    cfg: TrainConfig,
    members: int,
    folds: int | None = None,
    fold: int | None = None,
    progress: bool = True,
    first_member: str | Path | None = None,
) -> dict[str, Any]:
    """Train (or finish) ``members`` members, combine them, measure the ensemble. With
    ``first_member`` (a finished single model of this data, variant, preset, split and
    schedule; "all" and "seeds" ensembles only) member 0 is a copy of it instead of a new
    training."""
    if members < 2:
        raise ConfigError("ensemble", f"must be at least 2 members, got {members}")
    roots, out = dataset_roots(data), Path(out)
    if first_member is not None and not (out / MEMBER_DIR.format(0) / "metrics.json").is_file():
        check_first_member(Path(first_member), roots, variant, preset, (cfg, folds, fold))
        shutil.copytree(first_member, out / MEMBER_DIR.format(0), dirs_exist_ok=True)
    runs = []
    for i in range(members):
        run_dir = out / MEMBER_DIR.format(i)
        done = run_dir / "metrics.json"
        if done.is_file():
            runs.append(json.loads(done.read_text()))
            continue
        runs.append(
            train(
                roots,
                run_dir,
                variant,
                preset,
                replace(cfg, bootstrap=i),
                folds,
                fold,
                resume=(run_dir / CHECKPOINT_FILE).exists(),
                progress=progress,
            )
        )
    paths = [out / MEMBER_DIR.format(i) / CHECKPOINT_FILE for i in range(members)]
    save_ensemble(out / CHECKPOINT_FILE, paths, extra={"folds": folds, "fold": fold})
    metrics = ensemble_metrics(out, roots, cfg)
    metrics.update(
        members=members, variant=variant, preset=preset, folds=folds, fold=fold, member_metrics=runs
    )
    fileio.write_text(out / "metrics.json", json.dumps(metrics, indent=2, default=float))
    run = {"variant": variant, "preset": preset, "data": [str(r) for r in roots]}
    run.update(folds=folds, fold=fold, ensemble=members, train=asdict(cfg))
    fileio.write_text(out / "config.json", json.dumps(run, indent=2))
    return metrics


# The TrainConfig fields a member of an "all" ensemble may hold apart from the single model it
# is to be member 0 of (its index, and how its run was resourced); every other field must match.
_OWN = (
    "bootstrap", "ensemble_sample", "num_workers", "cache_mib", "eval_every",
    "progress_val_examples", "checkpoint_every", "precision", "threads",
)  # fmt: skip


def check_first_member(
    model_dir: Path,
    roots: list[Path],
    variant: str,
    preset: str,
    schedule: tuple[TrainConfig, int | None, int | None],
) -> None:
    """``ConfigError`` unless the model in ``model_dir`` is what member 0 of this "all"
    ensemble would be: a finished single model of the same data, variant, preset, split and
    schedule (the config, folds and fold)."""
    cfg, folds, fold = schedule
    if cfg.ensemble_sample == "bootstrap":
        raise ConfigError(
            "first_member",
            "needs --ensemble-sample all or seeds (a bootstrap member is no single model)",
        )
    if not (model_dir / "metrics.json").is_file():
        raise ConfigError("first_member", f"{model_dir} holds no finished training")
    saved = json.loads((model_dir / "config.json").read_text())
    train_cfg = saved["train"]
    mine = asdict(cfg)
    differ = [
        k for k in mine if k not in _OWN and json.dumps(train_cfg.get(k)) != json.dumps(mine[k])
    ]
    run = {"variant": variant, "preset": preset, "folds": folds, "fold": fold}
    differ += [k for k, v in run.items() if saved.get(k) != v]
    if train_cfg.get("bootstrap", -1) != -1:
        differ.append("bootstrap (an ensemble member, not a single model)")
    if load_checkpoint(model_dir)["dataset_fingerprint"] != dataset_fingerprint(roots):
        differ.append("data")
    if differ:
        raise ConfigError("first_member", f"{model_dir} differs in {', '.join(differ)}")


def ensemble_metrics(
    out: Path, roots: list[Path], cfg: TrainConfig, splits_from: Path | None = None
) -> dict[str, Any]:
    """Validation metrics of the ensemble in ``out`` on its members' shared validation
    split (``splits_from``'s splits.json; default: member 0's folder), and a reliability
    diagram (those are objects none of them saw with folds)."""
    ensemble = load_model(load_checkpoint(out))
    where = out / MEMBER_DIR.format(0) if splits_from is None else splits_from
    val = load_split(where, "val", GraspDataset(roots, cfg.kinds, label=cfg.label))
    val = maybe_cached(val, cfg.cache_mib, 0)[0]  # decoded once for all members when it fits
    probs, raw = [], []
    for member in ensemble.members:
        logits, labels = predict_logits(member, val)
        probs.append(platt_scaled(logits, member.platt))
        raw.append(sigmoid(logits))
    p, p_raw = np.mean(probs, axis=0), np.mean(raw, axis=0)
    reliability_diagram(labels, p_raw, p, out / "reliability.png")
    ranked, pairs = within_state_auc(p, labels, state_groups(val))
    return {
        "val_accuracy": accuracy(p, labels),
        "val_auc": roc_auc(p, labels),
        "ece_before": expected_calibration_error(p_raw, labels),
        "ece_after": expected_calibration_error(p, labels),
        "member_spread_mean": float(np.std(probs, axis=0).mean()),
        # the branches of one held-out state ordered right by the mean (NaN: none branched)
        "val_within_state_auc": ranked,
        "val_within_state_pairs": pairs,
        "chance": float(max(labels.mean(), 1 - labels.mean())),
        "n_val": len(labels),
    }
