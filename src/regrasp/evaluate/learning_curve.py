"""The learning curve of the equal-budget comparison (docs/experiment_log.md, "30 minutes of
collection"): per model, against the minutes of collection on 2 cores, the oracle's
first-choice regret and within-state ranking AUC (means of easy and hard) and Table 2 with
the paper's recipe (mean of easy and hard), the cylinder baseline's Table 2 as a reference.

A source is one of:
- a ``experiments/branch_budget.sh`` folder (``budget.json`` says its scale: SCALE x 2.3 minutes
  of collection): one point per model with a replay (k1, k4, k16, k16_rank, k16_onpolicy,
  whose minutes include the on-policy round's own collection);
- a ``experiments/onpolicy_rounds.sh`` folder (``timing.json``): one point per round's model (curve
  ``onpolicy_rounds``), its minutes the collections up to that round, and the baseline on its
  placements (``cylinder_rounds``, dotted);
- a ``.json`` file of points recorded from a run whose folder is gone, as
  ``experiments/budget_figure.py --json`` writes ``curves_of``'s result: ``{model: [{"minutes": ...,
  "table2": ..., "regret": ..., ...}]}``.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from pathlib import Path

from regrasp import fileio
from regrasp.errors import ConfigError

MINUTES_PER_SCALE = 2.3  # experiments/branch_budget.sh: SCALE 1 sizes each collection to 2.3 min
SETS = ("easy", "hard")
BUDGET_FILE = "budget.json"  # a branch_budget.sh folder: {"scale": S}
TIMING_FILE = "timing.json"  # an onpolicy_rounds.sh folder: seconds per stage
# (key, axis label, factor for display): the three panels and the table's columns
PANELS = (
    ("regret", "first-choice regret (points)", 100),
    ("ranking_auc", "within-state ranking AUC", 1),
    ("table2", "Table 2, paper's recipe (%)", 100),
)

Curves = dict[str, list[dict]]


def _read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ConfigError("source", f"{path}: cannot be read as JSON ({e})") from e


def _mean(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return sum(kept) / len(kept) if kept else None


def _table2(folder: Path, model: str) -> float | None:
    paths = [folder / f"table2_{model}" / s / "metrics.json" for s in SETS]
    return _mean([_read_json(p)["overall"]["set_average"] for p in paths if p.is_file()])


def _replay(oracle: Path) -> dict[str, float | None]:
    """The oracle's first-choice regret and within-state ranking AUC, means of the sets."""
    sets = _read_json(oracle)["sets"]
    found = [sets[s] for s in SETS if s in sets]
    return {k: _mean([one.get(k) for one in found]) for k in ("regret", "ranking_auc")}


def rounds_points(folder: Path) -> Curves:
    """One onpolicy_rounds.sh folder: per round r, the minutes of collection up to it and
    Table 2 of model r (its oracle's regret and AUC where replayed), and the baseline."""
    timing = _read_json(folder / TIMING_FILE)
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


def _round_minutes(folder: Path, model: str) -> float:
    """An on-policy model's own round of collection, from its log ("... in N s"); else 0."""
    log = folder / f"{model}.collect.log"
    if not model.endswith("_onpolicy") or not log.is_file():
        return 0.0
    found = re.search(r" in (\d+) s", log.read_text())
    return float(found.group(1)) / 60 if found else 0.0


def budget_points(folder: Path) -> Curves:
    """One branch_budget.sh folder: per replayed model, minutes, regret, AUC and Table 2."""
    budget = _read_json(folder / BUDGET_FILE)
    scale = budget.get("scale") if isinstance(budget, dict) else None
    if isinstance(scale, bool) or not isinstance(scale, int | float) or scale <= 0:
        raise ConfigError("source", f"{folder / BUDGET_FILE}: scale must be a positive number")
    minutes = scale * MINUTES_PER_SCALE
    curves: Curves = {}
    for oracle in sorted(folder.glob("oracle_*/oracle.json")):
        model = oracle.parent.name.removeprefix("oracle_")
        point = {
            "minutes": minutes + _round_minutes(folder, model),
            "table2": _table2(folder, model),
        }
        curves[model] = [{**point, **_replay(oracle)}]
    cylinder = _table2(folder, "cylinder")
    if cylinder is not None:
        curves["cylinder"] = [{"minutes": minutes, "table2": cylinder}]
    return curves


def is_source(path: Path) -> bool:
    """Whether ``path`` is a folder this module reads (a budget or a rounds run)."""
    return (path / BUDGET_FILE).is_file() or (path / TIMING_FILE).is_file()


def curves_of(sources: Iterable[Path]) -> Curves:
    """Every source's points, merged per model and sorted by minutes."""
    curves: Curves = {}
    for source in map(Path, sources):
        if source.suffix == ".json":
            found = _read_json(source)
            if not isinstance(found, dict) or not all(isinstance(v, list) for v in found.values()):
                raise ConfigError("source", f"{source}: must map each model to a list of points")
        elif (source / TIMING_FILE).is_file():
            found = rounds_points(source)
        elif (source / BUDGET_FILE).is_file():
            found = budget_points(source)
        else:
            raise ConfigError(
                "source",
                f"{source}: neither a points .json nor a folder with {BUDGET_FILE} "
                f"or {TIMING_FILE}",
            )
        for model, points in found.items():
            curves.setdefault(model, []).extend(points)
    for points in curves.values():
        points.sort(key=lambda p: p["minutes"])
    return dict(sorted(curves.items()))


def _cell(point: dict, key: str, factor: int) -> str:
    value = point.get(key)
    if value is None:
        return "-"
    return f"{value * factor:.1f}" if factor == 100 else f"{value:.2f}"


def markdown(curves: Curves) -> str:
    """One row per model and point: minutes, regret (points), ranking AUC, Table 2 (%)."""
    rows = [
        "| model | collection (min) | regret (points) | ranking AUC | Table 2 (%) |",
        "|---|---|---|---|---|",
    ]
    for model, points in curves.items():
        for p in points:
            cells = " | ".join(_cell(p, key, factor) for key, _, factor in PANELS)
            rows.append(f"| {model} | {p['minutes']:.1f} | {cells} |")
    return "\n".join(rows) + "\n"


def plot(curves: Curves, out: Path) -> Path:
    """The three panels against minutes; the baselines as horizontal lines."""
    plt = fileio.pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for model, points in curves.items():
        for ax, (key, label, factor) in zip(axes, PANELS, strict=True):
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
    out.parent.mkdir(parents=True, exist_ok=True)
    fileio.save_figure(fig, out)
    plt.close(fig)
    return out
