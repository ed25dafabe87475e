"""How much a model's predictions lean on the objects' colours.

    python experiments/hue_probe.py MODEL_DIR [MODEL_DIR ...] [--data DATA_DIR,DATA_DIR...]

For each `regrasp train --out` folder: a fixed draw of 3,000 examples of its validation
split (the held-out training objects), scored with the front images as they are and turned
about the grey axis by a third and by two thirds of a turn (red to green to blue:
`train.augment.hue_rotation_matrices`), everything else unchanged. The objects' colours are
drawn independently of every physical property (docs/objects.md), so a model that has learned
the physics should score the three alike; accuracy, ROC-AUC and the mean calibrated
prediction for each. ``--data``: the examples of the model's split from these datasets
instead of its own, the same trials in other colours (`collect --object-colour`: a model
trained on drawn colours scored on the objects' own, and the other way round).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import torch

from regrasp import fields as F
from regrasp.data.dataset import GraspDataset
from regrasp.data.splits import load_split
from regrasp.model.checkpoint import load_checkpoint, model_from_checkpoint
from regrasp.train.augment import hue_rotation_matrices, turn_hue
from regrasp.train.batching import predict_logits
from regrasp.train.metrics import accuracy, platt_scaled, roc_auc

EXAMPLES = 3000


class Turned(torch.utils.data.Dataset):
    """``ds`` with every front image turned by ``angle_rad`` about the grey axis."""

    def __init__(self, ds: GraspDataset, angle_rad: float):
        self.ds = ds
        self.m = hue_rotation_matrices(torch.tensor([angle_rad], dtype=torch.float64))

    def __len__(self) -> int:
        return len(self.ds)

    def __getitem__(self, i: int) -> dict:
        item = dict(self.ds[i])
        item[F.RGB] = turn_hue(item[F.RGB][None], self.m)[0]
        return item


def probe(model_dir: Path, data: list[Path] | None = None) -> list[tuple[str, float, float, float]]:
    config = json.loads((model_dir / "config.json").read_text())
    own = [Path(d) for d in config["data"]]
    if data is not None and len(data) != len(own):
        sys.exit(f"--data: {len(data)} folders for a model trained on {len(own)}")
    val = load_split(model_dir, "val", GraspDataset(data or own), other_folders=bool(data))
    rows = np.random.default_rng(0).choice(len(val), min(EXAMPLES, len(val)), replace=False)
    val = val.subset(np.sort(rows))
    model = model_from_checkpoint(load_checkpoint(model_dir))
    out = []
    for name, angle in (
        ("as rendered", 0.0),
        ("1/3 turn", 2 * math.pi / 3),
        ("2/3 turn", 4 * math.pi / 3),
    ):
        logits, labels = predict_logits(model, Turned(val, angle))
        p = platt_scaled(logits, model.platt)
        out.append((name, accuracy(p, labels), roc_auc(p, labels), float(p.mean())))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("models", nargs="+", type=Path, help="`regrasp train --out` folders")
    parser.add_argument(
        "--data",
        type=lambda text: [Path(d) for d in text.split(",")],
        help="comma-separated dataset folders holding the models' trials in other colours",
    )
    args = parser.parse_args()
    torch.set_num_threads(2)
    where = f" of {', '.join(map(str, args.data))}" if args.data else ""
    for model in args.models:
        print(f"{model}: {EXAMPLES} validation examples{where} (held-out training objects)")
        for name, acc, auc, mean_p in probe(model, args.data):
            print(f"  {name:<12} accuracy {acc:6.1%}  AUC {auc:.3f}  mean prediction {mean_p:6.1%}")


if __name__ == "__main__":
    main()
