"""Sim-to-real: a model trained in simulation scores recorded real grasps (an imported
Feeling-of-Success folder, ``regrasp import-fos``) as they are, with no action.

Reported: accuracy raw and after the model's own Platt scaling (fitted in simulation), with
Wilson intervals, the majority-class rate (chance), ROC-AUC, ECE before and after scaling,
per object, and a reliability diagram -- Taxim's authors' check of a grasp-stability model
trained on simulated touch.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from regrasp import fields as F
from regrasp import fileio
from regrasp.data.dataset import GraspDataset
from regrasp.errors import ConfigError
from regrasp.evaluate.table2 import wilson_interval
from regrasp.model.checkpoint import load_checkpoint, single_model
from regrasp.model.config import NO_ACTION_VARIANTS
from regrasp.train.batching import predict_logits
from regrasp.train.metrics import (
    accuracy,
    expected_calibration_error,
    platt_scaled,
    reliability_diagram,
    roc_auc,
    sigmoid,
)

TRANSFER_FILE, TRANSFER_TABLE, RELIABILITY_FILE = "transfer.json", "transfer.md", "reliability.png"


def _rate(k: int, n: int) -> dict[str, float]:
    lo, hi = wilson_interval(k, n)
    return {"rate": k / n if n else float("nan"), "ci95": [lo, hi], "k": k, "n": n}


def evaluate_transfer(
    checkpoint: str | Path, data: list[str | Path], out: str | Path
) -> dict[str, Any]:
    """Score every grasp of ``data`` with ``checkpoint``'s no-action model; write
    transfer.json, transfer.md and reliability.png into ``out``; return the results."""
    ckpt = load_checkpoint(checkpoint)
    model = single_model(ckpt, "evaluate-transfer")
    if model.cfg.use_action:
        raise ConfigError(
            "checkpoint",
            f"holds a '{ckpt['variant']}' model, which needs an "
            "action and a pose the recorded grasps lack; train a no-action "
            f"variant ({', '.join(NO_ACTION_VARIANTS)})",
        )
    ds = GraspDataset(data, label=F.LABEL_SIM)
    logits, labels = predict_logits(model, ds)
    a, b = (float(v) for v in model.platt)
    raw, calibrated = sigmoid(logits), platt_scaled(logits, (a, b))
    correct = (calibrated > 0.5) == (labels > 0.5)
    names = ds.object_names
    per_object = {
        str(name): _rate(int(correct[names == name].sum()), int((names == name).sum()))
        for name in sorted(set(names.tolist()))
    }
    successes = int(labels.sum())
    result = {
        "checkpoint": ckpt["path"],
        "variant": ckpt["variant"],
        "preset": ckpt["preset"],
        "data": [str(d) for d in data],
        "grasps": len(labels),
        "objects": len(per_object),
        "success_rate": successes / len(labels),
        "chance": max(successes, len(labels) - successes) / len(labels),
        "accuracy_raw": accuracy(raw, labels),
        "accuracy": _rate(int(correct.sum()), len(labels)),
        "auc": roc_auc(logits, labels),
        "ece_before": expected_calibration_error(raw, labels),
        "ece_after": expected_calibration_error(calibrated, labels),
        "mean_predicted": float(calibrated.mean()),
        "platt": [a, b],
        "per_object": per_object,
    }
    out = Path(out)
    fileio.write_text(out / TRANSFER_FILE, json.dumps(result, indent=2))
    fileio.write_text(out / TRANSFER_TABLE, transfer_markdown(result))
    reliability_diagram(labels, raw, calibrated, out / RELIABILITY_FILE)
    return result


def transfer_markdown(r: dict[str, Any]) -> str:
    acc = r["accuracy"]
    lo, hi = (100 * v for v in acc["ci95"])
    auc = "-" if np.isnan(r["auc"]) else f"{r['auc']:.3f}"
    lines = [
        f"Sim-to-real: `{r['variant']}` ({r['preset']} preset, `{r['checkpoint']}`) on "
        f"{r['grasps']} recorded grasps of {r['objects']} objects (`{', '.join(r['data'])}`).",
        "",
        "| Accuracy (Platt-scaled) | 95% CI | Raw | Chance | ROC-AUC | ECE raw -> scaled | "
        "Success rate: real / predicted |",
        "|---|---|---|---|---|---|---|",
        f"| {100 * acc['rate']:.1f}% | {lo:.1f}-{hi:.1f}% | {100 * r['accuracy_raw']:.1f}% | "
        f"{100 * r['chance']:.1f}% | {auc} | {r['ece_before']:.3f} -> {r['ece_after']:.3f} | "
        f"{100 * r['success_rate']:.1f}% / {100 * r['mean_predicted']:.1f}% |",
        "",
        "| Object | Grasps | Accuracy | 95% CI |",
        "|---|---|---|---|",
    ]
    for name, o in r["per_object"].items():
        lo, hi = (100 * v for v in o["ci95"])
        lines.append(f"| {name} | {o['n']} | {100 * o['rate']:.1f}% | {lo:.1f}-{hi:.1f}% |")
    return "\n".join(lines) + "\n"
