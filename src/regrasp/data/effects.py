"""Does the action matter in a dataset? Trial success by the regrasp's force and by its vertical
motion at each starting height (`regrasp dataset effects`).

Read from the ``grasp`` examples (one per trial: the first grasp's state, the random regrasp,
the outcome). The paper's robot: stronger grasps held more often, and moving down helped most
when the first grasp was high on the object. In a world where the grasp decides, these tables
are not flat.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from regrasp import fields as F
from regrasp.data.shards import COLLECTION_FILE, read_collection
from regrasp.sim.config import ActionRanges, SimConfig

FORCE_BANDS = 5  # equal-width bands of the force range
DZ_BINS = 4  # equal-width bins of the vertical motion's range
HEIGHT_BINS = 3  # terciles of the first grasp's height (low, middle, high)


def _ranges(roots: list[Path]) -> ActionRanges:
    first = roots[0] / COLLECTION_FILE
    if not first.is_file():
        return ActionRanges.from_config()
    return SimConfig.from_dict(read_collection(roots[0])["collect_config"]["sim"]).action_ranges()


def _cells(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Bin index of each value (the last bin includes its upper edge)."""
    return np.clip(np.searchsorted(edges, values, side="right") - 1, 0, len(edges) - 2)


def _rates(success: np.ndarray, cells: np.ndarray, n: int) -> tuple[list, list]:
    trials = [int((cells == i).sum()) for i in range(n)]
    rates = [float(success[cells == i].mean()) if t else None for i, t in enumerate(trials)]
    return rates, trials


def action_effects(root: str | Path | list) -> dict:
    """Success by force band, and by vertical motion x first-grasp height (terciles)."""
    from regrasp.data.dataset import GraspDataset

    ds = GraspDataset(root, kinds=("grasp",))
    success = ds.vectors(F.LABEL_SIM).astype(float)
    force = ds.vectors(F.FORCE_AFTER).astype(float)
    dz = ds.vectors(F.ACTION)[:, 2].astype(float)
    height = ds.vectors(F.POSE)[:, 2].astype(float)
    r = _ranges(ds.roots)
    force_edges = np.linspace(*r.force_range_n, FORCE_BANDS + 1)
    m = r.max_translation_m
    dz_edges = np.linspace(-m, m, DZ_BINS + 1)
    height_edges = np.quantile(height, np.linspace(0, 1, HEIGHT_BINS + 1))
    by_force, force_trials = _rates(success, _cells(force, force_edges), FORCE_BANDS)
    h_cells, dz_cells = _cells(height, height_edges), _cells(dz, dz_edges)
    grid = [
        _rates(success[h_cells == h], dz_cells[h_cells == h], DZ_BINS) for h in range(HEIGHT_BINS)
    ]
    return {
        "trials": len(success),
        "success_rate": float(success.mean()),
        "force_edges_n": force_edges.tolist(),
        "by_force": by_force,
        "by_force_trials": force_trials,
        "dz_edges_m": dz_edges.tolist(),
        "height_edges_m": height_edges.tolist(),
        "by_dz_and_height": [g[0] for g in grid],
        "by_dz_and_height_trials": [g[1] for g in grid],
    }


def _cell(rate, trials: int) -> str:
    return "-" if rate is None else f"{rate:.0%} ({trials})"


def _row(label: str, rates: list, trials: list) -> str:
    return (
        f"| {label} | " + " | ".join(_cell(r, t) for r, t in zip(rates, trials, strict=True)) + " |"
    )


def format_effects(e: dict) -> str:
    fe, de, he = e["force_edges_n"], e["dz_edges_m"], e["height_edges_m"]
    force_head = " | ".join(f"{fe[i]:.1f}-{fe[i + 1]:.1f}" for i in range(len(fe) - 1))
    dz_head = " | ".join(f"{de[i] * 100:+.0f}..{de[i + 1] * 100:+.0f}" for i in range(len(de) - 1))
    lines = [
        f"{e['trials']} trials, {e['success_rate']:.1%} held.",
        "",
        "Success by the regrasp's force (trials):",
        "",
        f"| force (N) | {force_head} |",
        "|---" * len(fe) + "|",
        _row("success", e["by_force"], e["by_force_trials"]),
        "",
        "Success by vertical motion and first-grasp height (trials):",
        "",
        f"| first grasp z (cm) \\ dz (cm) | {dz_head} |",
        "|---" * len(de) + "|",
    ]
    for h, (rates, trials) in enumerate(
        zip(e["by_dz_and_height"], e["by_dz_and_height_trials"], strict=True)
    ):
        lines.append(_row(f"{he[h] * 100:.1f}-{he[h + 1] * 100:.1f}", rates, trials))
    return "\n".join(lines)
