"""The learning curve of the equal-budget comparison (docs/evaluate.md), from its run folders.

    python tools/budget_figure.py runs/budget runs/budget30 [--out docs/figures/branch_budget.png]

Each folder is one `tools/branch_budget.sh` run; its `budget.json` says the scale (SCALE x 2.3
minutes of collection on 2 cores). A .json file instead holds points recorded from a run whose
folder is gone, as --json writes them. Per model (k1, k4, k16, k16_rank, k16_onpolicy, whose
minutes include the on-policy round's own collection) the figure plots, against the minutes,
the oracle's first-choice regret and within-state ranking AUC (means of easy and hard) and
Table 2 with the paper's recipe (mean of easy and hard), the
cylinder baseline's Table 2 as a reference; it prints the same numbers as a Markdown table.
A folder with a `timing.json` is one `tools/onpolicy_rounds.sh` run instead: one point per
round's model (curve "onpolicy_rounds"), its minutes the collections up to that round, and
the baseline on its placements (dotted line "cylinder_rounds").
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

MINUTES_PER_SCALE = 2.3  # tools/branch_budget.sh: SCALE 1 sizes each collection to 2.3 min
SETS = ("easy", "hard")


def _mean(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return sum(kept) / len(kept) if kept else None


def _table2(folder: Path, model: str) -> float | None:
    paths = [folder / f"table2_{model}" / s / "metrics.json" for s in SETS]
    return _mean(
        [json.loads(p.read_text())["overall"]["set_average"] for p in paths if p.is_file()]
    )


def _replay(oracle: Path) -> dict[str, float | None]:
    """The oracle's first-choice regret and within-state ranking AUC, means of the sets."""
    sets = json.loads(oracle.read_text())["sets"]
    return {k: _mean([sets[s].get(k) for s in SETS]) for k in ("regret", "ranking_auc")}


def rounds_points(folder: Path) -> dict[str, list[dict]]:
    """One tools/onpolicy_rounds.sh folder: per round r, the minutes of collection up to it
    and Table 2 of model r (its oracle's regret and AUC where replayed), and the baseline."""
    timing = json.loads((folder / "timing.json").read_text())
    points, seconds, r = [], 0.0, 0
    while f"collect_r{r}" in timing:
        seconds += timing[f"collect_r{r}"]
        point = {"minutes": seconds / 60, "table2": _table2(folder, f"r{r}")}
        oracle = folder / f"oracle_r{r}" / "oracle.json"
        if oracle.is_file():
            point.update(_replay(oracle))
        points.append(point)
        r += 1
    curves = {"onpolicy_rounds": points}
    cylinder = _table2(folder, "cylinder")
    if cylinder is not None:
        curves["cylinder_rounds"] = [{"minutes": seconds / 60, "table2": cylinder}]
    return curves


def folder_points(folder: Path) -> dict[str, dict]:
    """Per model of one budget folder: minutes, regret, ranking AUC and Table 2 (means)."""
    minutes = json.loads((folder / "budget.json").read_text())["scale"] * MINUTES_PER_SCALE
    points = {}
    for oracle in sorted(folder.glob("oracle_*/oracle.json")):
        model = oracle.parent.name.removeprefix("oracle_")
        extra_min = 0.0  # an on-policy round's own collection, from its log ("... in N s")
        log = folder / f"{model}.collect.log"
        if model.endswith("_onpolicy") and log.is_file():
            extra_min = float(re.search(r" in (\d+) s", log.read_text()).group(1)) / 60
        points[model] = {"minutes": minutes + extra_min, "table2": _table2(folder, model)}
        points[model].update(_replay(oracle))
    cylinder = _table2(folder, "cylinder")
    if cylinder is not None:
        points["cylinder"] = {"minutes": minutes, "table2": cylinder}
    return points


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/figures/branch_budget.png"))
    parser.add_argument("--json", type=Path, default=None, help="write the points here too")
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves: dict[str, list[dict]] = {}
    for folder in args.folders:
        if folder.suffix == ".json":  # {model: [points]}, as --json writes them
            for model, points in json.loads(folder.read_text()).items():
                curves.setdefault(model, []).extend(points)
            continue
        if (folder / "timing.json").is_file():
            for model, points in rounds_points(folder).items():
                curves.setdefault(model, []).extend(points)
            continue
        for model, point in folder_points(folder).items():
            curves.setdefault(model, []).append(point)
    if args.json is not None:
        args.json.write_text(json.dumps(curves, indent=2))
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    panels = (
        ("regret", "first-choice regret (points)", 100),
        ("ranking_auc", "within-state ranking AUC", 1),
        ("table2", "Table 2, paper's recipe (%)", 100),
    )
    print("| model | collection (min) | regret (points) | ranking AUC | Table 2 |")
    print("|---|---|---|---|---|")
    for model, points in sorted(curves.items()):
        points.sort(key=lambda p: p["minutes"])
        for p in points:
            cells = [
                "-" if p.get(k) is None else f"{p[k] * f:.1f}" if f == 100 else f"{p[k]:.2f}"
                for k, _, f in panels
            ]
            print(f"| {model} | {p['minutes']:.1f} | " + " | ".join(cells) + " |")
        for ax, (key, label, factor) in zip(axes, panels, strict=True):
            xs = [p["minutes"] for p in points if p.get(key) is not None]
            ys = [p[key] * factor for p in points if p.get(key) is not None]
            if xs and model.startswith("cylinder"):  # the baseline learns nothing: its level
                dotted = model != "cylinder"  # the rounds' own placements
                ax.axhline(ys[-1], color="k", linestyle=":" if dotted else "--", label=model)
            elif xs:
                ax.plot(xs, ys, "o-", label=model)
                ax.set_xlabel("collection on 2 cores (min)")
                ax.set_ylabel(label)
    handles, labels = axes[2].get_legend_handles_labels()  # every curve has a Table 2
    fig.legend(handles, labels, fontsize=8, loc="center right")
    fig.tight_layout(rect=(0, 0, 0.89, 1))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
