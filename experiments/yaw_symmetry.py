"""Does turning the gripper one way help? The data's answer and a model's.

    python experiments/yaw_symmetry.py DATA_DIR MODEL_DIR

DATA_DIR (a `regrasp collect` folder): the share of random regrasps that held, by their turn,
in five bins over the paper's +-17 degrees (branch 0 of on-policy data, the policy's own
choice, and the in-place branches of `--force-sweep` left out). MODEL_DIR (a `regrasp train`
folder): its calibrated prediction for a turn alone (no translation, the state's force) on
up to 150 of its held-out grasp states with contact on both GelSights
(`evaluate.analyses.held_out_states`): the mean at five turns, and how many states predict
-17 degrees above +17.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import h5py
import numpy as np

from regrasp import fields as F

BINS_DEG = (-17.0, -10.0, -3.0, 3.0, 10.0, 17.0)


def data_by_turn(data_dir: Path) -> str:
    collect = json.loads((data_dir / "collection.json").read_text())["collect_config"]
    swept_from = collect.get("branches", 1) - collect.get("force_sweep", 0)  # in place
    turns, held = [], []
    for shard in sorted(data_dir.glob("*.h5")):
        with h5py.File(shard, "r") as f:
            branch = f[F.BRANCH][:]
            keep = (f[F.KIND][:] == b"grasp") & (branch < swept_from)
            if collect.get("on_policy"):
                keep &= branch > 0
            turns.append(np.degrees(f[F.ACTION][:, 3][keep]))
            held.append(f[F.LABEL_SIM][:][keep])
    turn, ok = np.concatenate(turns), np.concatenate(held)
    cells = []
    for lo, hi in zip(BINS_DEG[:-1], BINS_DEG[1:], strict=True):
        m = (turn >= lo) & (turn <= hi if hi == BINS_DEG[-1] else turn < hi)
        cells.append(f"[{lo:+.0f}, {hi:+.0f}): {ok[m].mean():.1%} of {m.sum()}")
    return f"{data_dir}: random regrasps held, by turn (deg): " + "; ".join(cells)


def model_by_turn(model_dir: Path) -> str:
    from regrasp.evaluate.analyses import _sweep, held_out_states

    _, scorer, states = held_out_states(model_dir, max_states=150)
    yaw_deg = np.linspace(-17.0, 17.0, 35)
    curves = []
    for s in states:
        c = np.zeros((len(yaw_deg), 5))
        c[:, 3] = np.radians(yaw_deg)
        c[:, 4] = float(s[F.FORCE_BEFORE])
        curves.append(_sweep(scorer, s, c))
    curves = np.array(curves)
    at = [0, 8, 17, 26, 34]
    means = ", ".join(f"{yaw_deg[i]:+.1f}: {curves[:, i].mean():.3f}" for i in at)
    left = int((curves[:, 0] > curves[:, -1]).sum())
    return (
        f"{model_dir}: mean predicted success by turn (deg) {means}; "
        f"-17 above +17 in {left} of {len(states)} states"
    )


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        sys.exit(__doc__)
    print(data_by_turn(Path(argv[0])))
    print(model_by_turn(Path(argv[1])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
