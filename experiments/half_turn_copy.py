"""A trained model read through the gripper's half-turn symmetry, without training it again.

    python experiments/half_turn_copy.py MODEL_DIR OUT_DIR

Copies a `regrasp train` folder (a single model) to OUT_DIR with `half_turn` set in its model
config (`regrasp.model.symmetry`): the same weights, and every state the planner asks about
read in the first grasps' yaw range. A state a model trained without it saw only there then
reads as one it has seen. OUT_DIR must not exist.
"""

from __future__ import annotations

import io
import json
import shutil
import sys
from pathlib import Path

import torch

from regrasp import fileio
from regrasp.model.checkpoint import CHECKPOINT_FILE, load_checkpoint


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        sys.exit(__doc__)
    src, out = Path(argv[0]), Path(argv[1])
    if out.exists():
        sys.exit(f"{out}: already exists")
    ckpt = load_checkpoint(src)  # checked: checksums, finite, a readable config
    if "members" in ckpt:
        sys.exit(f"{src}: an ensemble; copy a single model")
    if ckpt["model_config"].get("half_turn"):
        sys.exit(f"{src}: already reads states by the half-turn")
    raw = torch.load(src / CHECKPOINT_FILE, map_location="cpu", weights_only=True)
    raw["model_config"] = json.dumps(dict(ckpt["model_config"], half_turn=True))
    shutil.copytree(src, out)
    buffer = io.BytesIO()
    torch.save(raw, buffer)
    fileio.replace_atomically(
        out / CHECKPOINT_FILE, lambda tmp: Path(tmp).write_bytes(buffer.getbuffer())
    )
    load_checkpoint(out)
    print(f"{out}: {src} with half_turn")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
