"""Where a learned policy's episodes end: the lifts it chose and those the regrasp limit forced.

    python experiments/lift_breakdown.py EVAL_DIR [EVAL_DIR ...]

For each `regrasp evaluate --out` folder (its episodes.jsonl): the episodes lifted by choice
(the calibrated prediction above the threshold) and by the limit, how many of each held, and
the mean signed turn of their regrasps; for the forced ones the medians of the episode's
highest predicted success (and which regrasp had it), of its last, of its summed vertical
motion and of its summed turn; then the objects with the most forced lifts; last, the share of
decisions, and of the lifted grasps, at a yaw an odd number of half-turns from the first
grasps' range [-90, 90) degrees (expected over the first grasp's uniform yaw, as the episodes
do not record it; `regrasp.model.symmetry`).
"""

from __future__ import annotations

import json
import math
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from regrasp.evaluate.episode import Episode
from regrasp.evaluate.table2 import episode_stats


def episodes(folder: Path) -> list[dict]:
    path = folder / "episodes.jsonl"
    if not path.is_file():
        sys.exit(f"{folder}: not an evaluation folder (no episodes.jsonl)")
    return [json.loads(line) for line in path.read_text().splitlines() if line]


def walk(e: dict) -> tuple[float, float, float, float, float]:
    """(the highest predicted success, the index of the regrasp that had it, the last
    regrasp's, summed dz in cm, summed turn in degrees)."""
    acts = e["actions"]
    p = [a["predicted_success"] for a in acts if a["predicted_success"] is not None]
    dz_cm = 100.0 * sum(a["dz_m"] for a in acts)
    turn_deg = math.degrees(sum(a["dyaw_rad"] for a in acts))
    if not p:
        return (float("nan"), float("nan"), float("nan"), dz_cm, turn_deg)
    return (max(p), float(np.argmax(p)), p[-1], dz_cm, turn_deg)


def mean_turn_deg(es: list[dict]) -> float:
    """The mean signed turn of the executed regrasps (degrees; NaN when none)."""
    turns = [math.degrees(a["dyaw_rad"]) for e in es for a in e["actions"]]
    return float(np.mean(turns)) if turns else float("nan")


def outside_share(turn_deg: float) -> float:
    """The chance that a first grasp's yaw, uniform in [-90, 90) degrees, turned by
    ``turn_deg`` lies an odd number of half-turns from that range."""
    c = abs(turn_deg) % 360.0
    return (c if c <= 180.0 else 360.0 - c) / 180.0


def half_turn_line(eps: list[dict]) -> str:
    at_decision, lifted = [], {True: [], False: []}
    for e in eps:
        turned = 0.0
        for a in e["actions"]:
            at_decision.append(outside_share(turned))  # the state this regrasp was chosen in
            turned += math.degrees(a["dyaw_rad"])
        lifted[e["forced_lift"]].append(outside_share(turned))
    mean = {k: float(np.mean(v)) if v else float("nan") for k, v in lifted.items()}
    return (
        f"  an odd half-turn from the first grasps' yaw range: {np.mean(at_decision):.0%} of "
        f"{len(at_decision)} decisions; lifted grasps {mean[False]:.0%} (chosen), "
        f"{mean[True]:.0%} (forced)"
    )


def summary(folder: Path) -> str:
    eps = episodes(folder)
    forced = [e for e in eps if e["forced_lift"]]
    chosen = [e for e in eps if not e["forced_lift"]]
    st = episode_stats([Episode(**e) for e in eps])  # the chosen / forced counts' one home
    lines = [
        f"{folder}: {st['successes']} of {st['trials']} held",
        f"  lifts chosen: {st['lifts_chosen_held']} of {st['lifts_chosen']} held, "
        f"median {np.median([e['regrasps'] for e in chosen]) if chosen else float('nan'):.0f} "
        "regrasps",
        f"  lifts forced: {st['lifts_forced_held']} of {st['lifts_forced']} held",
        f"  mean turn a regrasp: {mean_turn_deg(chosen):+.1f} deg (chosen), "
        f"{mean_turn_deg(forced):+.1f} deg (forced)",
    ]
    if forced:
        w = np.array([walk(e) for e in forced])
        lines.append(
            f"  forced, medians: highest predicted success {np.nanmedian(w[:, 0]):.2f} at "
            f"regrasp {np.nanmedian(w[:, 1]):.0f}, the last {np.nanmedian(w[:, 2]):.2f}; "
            f"summed dz {np.median(w[:, 3]):+.1f} cm, summed turn {np.median(w[:, 4]):+.0f} deg"
        )
        top = Counter(e["object_name"] for e in forced).most_common(5)
        lines.append("  most forced: " + ", ".join(f"{o} {n}" for o, n in top))
    lines.append(half_turn_line(eps))
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    if not argv:
        sys.exit(__doc__)
    print("\n".join(summary(Path(a)) for a in argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
