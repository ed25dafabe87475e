"""Recorded failures of the cylinder baseline, as small film strips for docs/sim.md.

    python experiments/failure_strips.py            # writes docs/episodes/<object>.png

For each object below, the first of the evaluation's episodes (seeds 0-4, as `regrasp record
--policy cylinder --seed S` runs them) in which the baseline drops the object is recorded
and six of its frames, from the close to the end of the hold, are laid side by side. The full
episode is `regrasp record --objects SET --object NAME --policy cylinder --seed S --out F.mp4`.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image, ImageSequence

from regrasp.evaluate.record import record_episode
from regrasp.policy.build import build_policy
from regrasp.sim.objects import load_object_set

OUT = Path(__file__).resolve().parents[1] / "docs/episodes"
CASES = (("easy", "sponge"), ("hard", "marker"), ("hard", "top_heavy_can"), ("hard", "mug"))
FRACTIONS = (0.5, 0.55, 0.6, 0.65, 0.7, 0.95)  # of the episode's frames: approach to hold
SCALE = 0.6


def strip(gif: Path) -> Image.Image:
    frames = [f.convert("RGB").copy() for f in ImageSequence.Iterator(Image.open(gif))]
    picked = [frames[min(len(frames) - 1, int(f * len(frames)))] for f in FRACTIONS]
    rows = np.concatenate([np.asarray(f) for f in picked], axis=0)  # one frame per row
    img = Image.fromarray(rows)
    return img.resize((int(img.width * SCALE), int(img.height * SCALE)), Image.LANCZOS)


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    for set_name, name in CASES:
        objects = load_object_set(set_name)
        with tempfile.TemporaryDirectory() as tmp:
            for seed in range(5):
                gif = Path(tmp) / f"{name}_{seed}.gif"
                policy = build_policy("cylinder", None)
                episode, _ = record_episode(objects, name, policy, gif, seed=seed)
                if not episode.success:
                    strip(gif).quantize(colors=128).save(OUT / f"{name}.png", optimize=True)
                    print(f"{set_name}/{name}: seed {seed} dropped -> {OUT / (name + '.png')}")
                    break
            else:
                print(f"{set_name}/{name}: held in seeds 0-4", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
