"""Trained models of one split as one ensemble folder, for any command that takes --checkpoint.

    python experiments/combine_models.py OUT MODEL_DIR MODEL_DIR [MODEL_DIR ...]

Each MODEL_DIR is a finished `regrasp train --out` folder; all must hold the same variant,
preset, model config, data and world (`model.checkpoint.save_ensemble` checks) and the same
train / calibration / validation split (checked here), so that `evaluate --held-out OUT`
holds out what every member held out. Unlike `regrasp train --ensemble K`, the members may
have been trained with different training options (say one with `--hue-augment`). OUT gets
`checkpoint.pt` (the members, each with its own normalisation and Platt scaling; a planner
reads the mean of their calibrated predictions), the members' `splits.json` and a
`config.json` naming the members, and the ensemble's `metrics.json` on the shared validation
split (accuracy, AUC, ECE, within-state AUC, as `regrasp train --ensemble` writes), with its
`reliability.png`. OUT must not exist.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from regrasp import fileio
from regrasp.model.checkpoint import CHECKPOINT_FILE, save_ensemble
from regrasp.train.config import TrainConfig
from regrasp.train.ensemble import ensemble_metrics


def combine(out: Path, members: list[Path]) -> None:
    if out.exists():
        sys.exit(f"{out}: exists; name a new folder")
    splits = [(m / "splits.json").read_text() for m in members]
    if any(json.loads(s) != json.loads(splits[0]) for s in splits[1:]):
        sys.exit(f"{members}: the members were trained on different splits")
    configs = [json.loads((m / "config.json").read_text()) for m in members]
    fileio.claim_folder(out, "training")  # marked as a training's folder, as train's are
    first = configs[0]
    save_ensemble(
        out / CHECKPOINT_FILE,
        [m / CHECKPOINT_FILE for m in members],
        extra={"folds": first.get("folds"), "fold": first.get("fold")},
    )
    shutil.copy(members[0] / "splits.json", out / "splits.json")
    config = {k: first.get(k) for k in ("variant", "preset", "data", "folds", "fold")}
    config.update(ensemble=len(members), members=[str(m) for m in members])
    config["train"] = first.get("train")  # member 0's, where one config is read
    config["member_train"] = [c.get("train") for c in configs]
    fileio.write_text(out / "config.json", json.dumps(config, indent=2))
    roots = [Path(d) for d in first["data"]]
    metrics = ensemble_metrics(out, roots, TrainConfig(cache_mib=0), splits_from=out)
    metrics.update(members=len(members), member_dirs=[str(m) for m in members])
    fileio.write_text(out / "metrics.json", json.dumps(metrics, indent=2, default=float))


def main() -> None:
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    out, members = Path(sys.argv[1]), [Path(a) for a in sys.argv[2:]]
    combine(out, members)
    m = json.loads((out / "metrics.json").read_text())
    print(
        f"wrote {out}: {len(members)} members; validation accuracy {m['val_accuracy']:.1%}, "
        f"AUC {m['val_auc']:.3f}, within-state AUC {m['val_within_state_auc']:.3f}"
    )


if __name__ == "__main__":
    main()
