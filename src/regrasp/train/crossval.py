"""The paper's Table 1: K-fold cross-validation by object for every variant.

For each variant and fold a model is trained on the other folds' objects and evaluated on the
held-out objects: accuracy mean +- standard error over folds, ROC-AUC and ECE, and the chance
row (the majority-class rate of each test fold). The paper's real-robot numbers stand beside.
On data with branches (``collect --branches K``) the table adds the within-state AUC: the
share of the held-out states' (held, dropped) branch pairs each model orders right.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from regrasp import fileio
from regrasp.data.dataset import GraspDataset, dataset_roots
from regrasp.model.config import NO_ACTION_VARIANTS
from regrasp.train.config import TrainConfig
from regrasp.train.loop import train

ROW_KEYS = ("model", "accuracy_mean", "accuracy_se", "auc", "ece_after", "within_state_auc")
DEFAULT_VARIANTS = ("vision", "tactile", "tactile_vision", "tactile_vision_no_action")
# Table 1 of Calandra et al. 2018: real robot, 3 folds by object, mean +- standard error (%).
PAPER_TABLE1 = {
    "chance": (62.80, 0.85),
    "vision": (73.03, 0.24),
    "tactile": (79.34, 0.66),
    "tactile_vision": (80.28, 0.68),
    "tactile_vision_no_action": (76.43, 0.42),
}
LABELS = {
    "chance": "Chance",
    "vision": "Vision (+ action)",
    "tactile": "Tactile (+ action)",
    "tactile_vision": "Tactile + Vision (+ action)",
    "tactile_vision_no_action": "Tactile + Vision (no action)",
    "no_pose": "Tactile + Vision (+ action, no pose)",
    "vision_no_action": "Vision (no action)",
    "tactile_no_action": "Tactile (no action)",
}


def _mean_se(values: list[float]) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    se = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else float("nan")
    return float(v.mean()), se


def crossval(
    data: str | Path | list[str | Path],
    out: str | Path,
    preset: str,
    cfg: TrainConfig,
    folds: int = 3,
    variants: tuple[str, ...] | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Train variants x folds under ``out/VARIANT/foldI``; write table1.md/.csv, crossval.json.
    Runs already finished (their metrics.json exists) are read back, not retrained. Without
    ``variants``: Table 1's, or on grasps without actions (imported real ones) the no-action
    variants, whose table has no paper column (the 2018 paper's rows predict future grasps)."""
    data = dataset_roots(data)
    real = not GraspDataset(data, cfg.kinds, label=cfg.label).has_actions()
    variants = variants or (NO_ACTION_VARIANTS if real else DEFAULT_VARIANTS)
    paper = {} if real else PAPER_TABLE1
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    runs = {
        v: [_fold_run(data, out, v, preset, cfg, folds, f, progress) for f in range(folds)]
        for v in variants
    }
    rows = _table_rows(runs, variants)
    result = {
        "preset": preset,
        "folds": folds,
        "data": ", ".join(map(str, data)),
        "train_config": {
            "iterations": cfg.iterations,
            "batch_size": cfg.batch_size,
            "lr": cfg.lr,
        },
        "wall_s": time.perf_counter() - start,
        "rows": [dict(zip(ROW_KEYS, r, strict=True)) for r in rows],
        "runs": runs,
        "paper": paper,
    }
    fileio.write_text(out / "crossval.json", json.dumps(result, indent=2, default=float))
    fileio.write_text(out / "table1.md", table_markdown(rows, result))
    fileio.write_text(out / "table1.csv", table_csv(rows, paper))
    return result


def _fold_run(
    data,
    out: Path,
    variant: str,
    preset: str,
    cfg: TrainConfig,
    folds: int,
    fold: int,
    progress: bool,
) -> dict[str, Any]:
    """One variant's run on one fold: its metrics, read back when it finished before."""
    run_dir = out / variant / f"fold{fold}"
    done = run_dir / "metrics.json"
    if done.is_file():
        return json.loads(done.read_text())
    resume = (run_dir / "checkpoint.pt").exists()
    return train(data, run_dir, variant, preset, cfg, folds, fold, resume=resume, progress=progress)


def _table_rows(runs: dict[str, list[dict]], variants: tuple[str, ...]) -> list[tuple]:
    """Table 1's rows: chance, then per variant (accuracy mean, standard error, AUC, ECE,
    within-state AUC: NaN where no fold has branch pairs)."""
    nan = float("nan")
    chance = [r["chance"] for r in runs[variants[0]]]
    rows = [("chance", *_mean_se([100 * c for c in chance]), nan, nan, nan)]
    for variant in variants:
        acc = _mean_se([100 * r["val_accuracy"] for r in runs[variant]])
        auc = float(np.nanmean([r["val_auc"] for r in runs[variant]]))
        ece = float(np.mean([r["ece_after"] for r in runs[variant]]))
        within = [r.get("val_within_state_auc", nan) for r in runs[variant]]
        within = [w for w in within if not math.isnan(w)]
        rows.append((variant, *acc, auc, ece, float(np.mean(within)) if within else nan))
    return rows


def _paper(model: str, paper: dict) -> str:
    if model not in paper:
        return "-"
    m, se = paper[model]
    return f"{m:.2f}% ± {se:.2f}%"


def _cell(value: float) -> str:
    return "-" if math.isnan(value) else f"{value:.3f}"


def table_markdown(rows: list[tuple], result: dict) -> str:
    branched = any(not math.isnan(r[5]) for r in rows)
    extra = ("within-state AUC | ", "---|") if branched else ("", "")
    lines = [
        f"Table 1, reproduced: {result['folds']}-fold cross-validation by object on "
        f"`{result['data']}` with the `{result['preset']}` preset "
        f"({result['train_config']['iterations']} iterations of batch "
        f"{result['train_config']['batch_size']}).",
        "",
        f"| Model | Accuracy (mean ± std. err.), ours | ROC-AUC | ECE after Platt | {extra[0]}"
        "Paper (real robot, Calandra et al. 2018) |",
        f"|---|---|---|---|{extra[1]}---|",
    ]
    for model, mean, se, auc, ece, within in rows:
        within_s = f"{_cell(within)} | " if branched else ""
        lines.append(
            f"| {LABELS.get(model, model)} | {mean:.2f}% ± {se:.2f}% | {_cell(auc)} | "
            f"{_cell(ece)} | {within_s}{_paper(model, result['paper'])} |"
        )
    return "\n".join(lines) + "\n"


def table_csv(rows: list[tuple], paper: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(
        [
            "model",
            "accuracy_mean_pct",
            "accuracy_se_pct",
            "auc",
            "ece_after",
            "within_state_auc",
            "paper_accuracy_mean_pct",
            "paper_accuracy_se_pct",
        ]
    )
    for model, mean, se, auc, ece, within in rows:
        ref = paper.get(model, (float("nan"), float("nan")))
        cells = [f"{v:.4f}" for v in (mean, se, auc, ece, within)]
        w.writerow([model, *cells, *ref])
    return buf.getvalue()
