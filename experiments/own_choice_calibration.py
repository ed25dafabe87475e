"""How well a model predicts the regrasps a policy chose, against random ones (winner's curse).

    python experiments/own_choice_calibration.py MODEL_DIR [MODEL_DIR ...]

For each `regrasp train --out` folder: its validation split (the held-out training objects)
of the data it was trained on, the `grasp` examples of the on-policy branched folders only
(collection.json names a policy), split into branch 0 (the collecting policy's own choice, a
random regrasp in the `exploration` fraction of states) and branches 1..K-1 (the paper's random
regrasps). For each part: how many, the model's mean calibrated prediction, the success rate,
and their difference (over-estimate, points). A planner that takes the top of thousands of
candidates gains from a model whose errors on its choices are small, which these numbers show
and the within-state AUC does not.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from regrasp import fields as F
from regrasp.data.dataset import GraspDataset
from regrasp.data.shards import read_collection
from regrasp.data.splits import load_split
from regrasp.model.checkpoint import load_checkpoint, model_from_checkpoint
from regrasp.train.batching import predict_logits
from regrasp.train.metrics import platt_scaled


def own_choice_table(model_dir: Path) -> list[tuple[str, int, float, float]]:
    config = json.loads((model_dir / "config.json").read_text())
    roots = [Path(d) for d in config["data"]]
    on_policy = [
        k for k, r in enumerate(roots) if read_collection(r)["collect_config"].get("on_policy")
    ]
    if not on_policy:
        sys.exit(f"{model_dir}: no on-policy folder among its data")
    val = load_split(model_dir, "val", GraspDataset(roots))
    keep = np.isin(val.folder_index(), on_policy) & (val.row_kinds == "grasp")
    val = val.subset(np.nonzero(keep)[0])
    model = model_from_checkpoint(load_checkpoint(model_dir))
    logits, labels = predict_logits(model, val)
    p = platt_scaled(logits, model.platt)
    own = val.vectors(F.BRANCH) == 0
    rows = []
    for name, part in (("own choice (branch 0)", own), ("random (branches 1..K-1)", ~own)):
        rows.append((name, int(part.sum()), float(p[part].mean()), float(labels[part].mean())))
    return rows


def main() -> None:
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for arg in sys.argv[1:]:
        print(f"{arg}: on-policy states of its validation objects, grasp examples")
        for name, n, predicted, held in own_choice_table(Path(arg)):
            print(
                f"  {name:<26} {n:>6}  predicted {predicted:6.1%}  held {held:6.1%}  "
                f"over-estimate {100 * (predicted - held):+5.1f} points"
            )


if __name__ == "__main__":
    main()
