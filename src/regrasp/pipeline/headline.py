"""The report's first section: the learned policy at the run's scale against vision and the
cylinder baseline on the same placements, beside the paper's real robot and the full
recipe's kept results (docs/results), and in one sentence whether it wins."""

from __future__ import annotations

import json
from pathlib import Path

from regrasp.pipeline.layout import RunLayout

POLICIES = ("tactile_vision", "vision", "cylinder")
STUDENT_TARGET_POINTS = 10  # the student's target on hard: the cylinder + 10 points, paired


def _set_average(folder: Path) -> float | None:
    path = folder / "metrics.json"
    return json.loads(path.read_text())["overall"]["set_average"] if path.is_file() else None


def _cell(rate: float | None) -> str:
    return "-" if rate is None else f"{rate:.1%}"


def _verdict(set_name: str, d: dict) -> str:
    if d["low"] != d["low"]:  # NaN: too few placements for an interval
        return f"cannot be compared on {set_name} ({d['placements']} paired placements)"
    interval = f"[{100 * d['low']:+.1f}, {100 * d['high']:+.1f}]"
    if d["low"] > 0:
        return f"**wins** on {set_name} by {100 * d['difference']:.1f} points {interval}"
    if d["high"] < 0:
        return f"**loses** on {set_name} by {-100 * d['difference']:.1f} points {interval}"
    return (
        f"is **level** on {set_name} ({100 * d['difference']:+.1f} points, the interval "
        f"{interval} holds zero)"
    )


def _recorded() -> tuple[dict, str]:
    """The full recipe's kept set averages and a note on where they come from."""
    from regrasp.evaluate.kept import FULL_RECIPE, KEPT_ROOT, recorded_rates

    folder = KEPT_ROOT / FULL_RECIPE
    if not (folder / "recipe.json").is_file():
        return {}, "no full recipe's results are kept in this checkout (docs/results)"
    return recorded_rates(folder), f"docs/results/{FULL_RECIPE} (`regrasp recipe --scale full`)"


def student_line() -> str:
    """The kept student recipe on hard against the cylinder and the +10 the student is meant
    to clear (docs/results/student), or nothing in a checkout without it."""
    from regrasp.evaluate.kept import KEPT_ROOT

    folder = KEPT_ROOT / "student" / "table2"
    path = folder / "student_minus_cylinder_hard.json"
    if not path.is_file():
        return ""
    d = json.loads(path.read_text())
    ceiling = json.loads((folder / "ceiling_minus_cylinder_hard.json").read_text())
    short = STUDENT_TARGET_POINTS - 100 * d["difference"]
    return (
        "This run trains no student (the demo's time); the kept student recipe (docs/results/"
        f"student, `regrasp recipe --scale student`) holds {d['success_a']:.1%} on hard "
        f"against the cylinder's {d['success_b']:.1%}, {100 * d['difference']:+.1f} "
        f"[{100 * d['low']:+.1f}, {100 * d['high']:+.1f}] paired: "
        + (f"{short:.1f} points short of the cylinder + 10" if short > 0 else "at least +10")
        + f"; its teacher (the ceiling) {100 * ceiling['difference']:+.1f}."
    )


def headline_section(run: Path) -> list[str]:
    """Empty where the run has no tactile+vision and cylinder evaluation of a set."""
    from regrasp.errors import RegraspError
    from regrasp.evaluate.compare import paired_difference
    from regrasp.evaluate.table2 import PAPER_TABLE2

    nan = float("nan")

    layout = RunLayout(run)
    sets = [
        s
        for s in ("easy", "hard")
        if all(_set_average(layout.evaluation(s, p)) is not None for p in POLICIES[::2])
    ]
    if not sets:
        return []
    recorded, source = _recorded()
    lines = [
        "## The learned policy against the cylinder baseline",
        "",
        "| objects | tactile+vision, this run | vision, this run | cylinder, this run | "
        "tactile+vision minus the cylinder [paired 95%] | the full recipe: tactile+vision / "
        "cylinder | paper (real robot): tactile+vision / vision / cylinder |",
        "|---|---|---|---|---|---|---|",
    ]
    verdicts = []
    for s in sets:
        rates = [_set_average(layout.evaluation(s, p)) for p in POLICIES]
        try:
            d = paired_difference(
                layout.evaluation(s, POLICIES[0]), layout.evaluation(s, "cylinder")
            )
        except RegraspError:  # figures without their episodes: nothing to pair
            d = {"difference": nan, "low": nan, "high": nan, "placements": 0}
        kept = recorded.get(s, {})
        full = f"{_cell(kept.get('recipe'))} / {_cell(kept.get('cylinder'))}"
        paper = " / ".join(f"{PAPER_TABLE2[s][p]:.1f}%" for p in POLICIES)
        diff = (
            "-"
            if d["low"] != d["low"]
            else f"{100 * d['difference']:+.1f} [{100 * d['low']:+.1f}, {100 * d['high']:+.1f}]"
        )
        lines.append(
            f"| {s} | " + " | ".join(map(_cell, rates)) + f" | {diff} ({d['placements']} "
            f"placements) | {full} | {paper} |"
        )
        verdicts.append(_verdict(s, d))
    lines += [
        "",
        "At this run's scale the paper's planner (random search, lift at p > 0.9) with the "
        "tactile+vision model, against the cylinder baseline, " + "; it ".join(verdicts) + ". "
        f"The full recipe's figures: {source}, 20 grasps per object on every easy and hard "
        "object. " + student_line(),
        "",
    ]
    return lines
