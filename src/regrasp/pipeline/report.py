"""`regrasp report RUN_DIR`: one Markdown and one HTML page of what a run folder holds.

It gathers, where present: the demo's scale and stage times (``demo.json``), the dataset
summary and example grid (``data/``), the trained models' held-out metrics
(``models/VARIANT/metrics.json``, ``models_round2/``), Table 1 (``crossval/table1.md``),
Table 2 per object set (``table2/SET/POLICY/metrics.json``, one folder per policy), the
minimum-force experiment (``min_force/``), the analyses figures (``analyses/``) and a recorded
episode (``episode.gif``); in an equal-budget or on-policy-rounds folder (``budget.json``,
``timing.json``), the learning curve (``learning_curve.png``, regrasp.evaluate.learning_curve).
"""

from __future__ import annotations

import json
from pathlib import Path

from regrasp import fileio
from regrasp.evaluate.table2 import markdown as table2_markdown
from regrasp.pipeline.headline import headline_section
from regrasp.pipeline.html import markdown_to_html
from regrasp.pipeline.layout import ROUND2_SET, RunLayout
from regrasp.sim.montage import CHANGE_LABEL, DISPLAY_GAIN

POLICY_ORDER = (
    "tactile_vision",
    "tactile_vision_recommended",
    "vision",
    "vision_recommended",
    "cylinder",
    "random",
    "learned",
)


def _results_section(run: Path) -> list[str]:
    """The paper against here, first: every Table 2 and minimum-force result of the run."""
    from regrasp.errors import RegraspError
    from regrasp.evaluate.results import results_markdown

    try:
        table = results_markdown([run])
    except RegraspError:  # nothing evaluated yet
        return []
    return [
        "## Results: the paper's and ours",
        "",
        "Made by `regrasp results`; the paper's "
        "recipe is its planner (random search, lift at p > 0.9), the recommended recipe "
        "is chosen by cross-validation on training objects (docs/model.md).",
        "",
        table,
    ]


def _set_note(set_dir: Path) -> str:
    """The round a set's Table 2 belongs to, where the run has an on-policy round."""
    if set_dir.name == ROUND2_SET:
        return ", models retrained with the on-policy data"
    if (set_dir.parent / ROUND2_SET).is_dir() and ROUND2_SET.startswith(set_dir.name + "_"):
        return ", models of the first round"
    return ""


def _table2_sections(run: Path) -> list[str]:
    out = []
    root = RunLayout(run).table2
    if not root.is_dir():
        return out
    for set_dir in sorted(p for p in root.iterdir() if p.is_dir()):
        results = {}
        found = {p.name: p for p in set_dir.iterdir() if (p / "metrics.json").is_file()}
        for name in sorted(found, key=lambda n: (POLICY_ORDER + (n,)).index(n)):
            results[name] = json.loads((found[name] / "metrics.json").read_text())
        if results:
            base = set_dir.name.split("_round")[0]
            note = _set_note(set_dir)
            out += [
                f"## Grasping the `{base}` objects (Table 2{note})",
                "",
                table2_markdown(results, base),
                "Per object: success rate (successes/trials). Average: the mean of the "
                "per-object rates, with the Wilson 95% interval of all trials pooled. "
                "Regrasps: closes after the first. Force: mean over successful grasps. "
                "Paper: the real robot's set average (Calandra et al. 2018).",
                "",
            ]
    return out


def _demo_section(run: Path) -> list[str]:
    path = RunLayout(run).demo_meta
    if not path.is_file():
        return []
    meta = json.loads(path.read_text())
    scale = meta["scale"]
    rows = ["| Stage | Wall time |", "|---|---|"]
    total = 0.0
    for name, st in meta.get("stages", {}).items():
        rows.append(f"| {name} | {st['seconds'] / 60:.1f} min |")
        total += st["seconds"]
    rows.append(f"| **all stages** | **{total / 60:.1f} min** |")
    iterations = scale["iterations"] or "the preset's"
    if scale.get("no_pose_iterations") not in (None, scale["iterations"]):
        iterations = f"{iterations} (no_pose: {scale['no_pose_iterations']})"
    if scale.get("recipe"):
        from regrasp.pipeline.recipe import recipe_scale

        r = recipe_scale(scale["recipe"])
        data = (
            f"the recipe at its `{r.name}` scale: {r.states0} random states of the `train` "
            f"objects and {r.rounds} x {r.round_states} that the latest model's policy "
            f"reaches, each branched {r.branches} ways; tactile+vision trained "
            f"{r.iterations} / {r.final_iterations} iterations; vision and no_pose: "
        )
    else:
        data = f"{scale['train_trials']} self-supervised trials on the `train` objects; "
    sizes = (
        data + f"`{scale['preset']}` model preset, "
        f"{iterations} iterations, validated on held-out "
        f"objects (fold 0 of {scale['folds']}); {scale['eval_trials']} grasps per object "
        f"and policy; {scale['min_force_trials']} minimum-force grasps per objective; "
        + (
            f"{scale['on_policy_trials']} on-policy trials, then retraining."
            if scale["on_policy_trials"]
            else "no paper-style on-policy round."
        )
    )
    return [f"Demo at scale **{scale['name']}**: {sizes}", "", *rows, ""]


def _models_section(run: Path) -> list[str]:
    out = []
    layout = RunLayout(run)
    for round2, title in ((False, "first round"), (True, "after on-policy round")):
        found = sorted(layout.models(round2).glob("*/metrics.json"))
        if not found:
            continue
        out += [
            f"## Trained models ({title})",
            "",
            "| Model | Train / calib. / val. examples | Val. accuracy | Chance | AUC | "
            "ECE before / after Platt |",
            "|---|---|---|---|---|---|",
        ]
        for path in found:
            m = json.loads(path.read_text())
            out.append(
                f"| {path.parent.name} | {m['n_train']} / {m['n_calib']} / "
                f"{m['n_val']} | {m['val_accuracy']:.1%} | {m['chance']:.1%} | "
                f"{m['val_auc']:.3f} | {m['ece_before']:.3f} / {m['ece_after']:.3f} |"
            )
        fold = json.loads(found[0].read_text()).get("fold")
        where = (
            "objects held out of training" if fold is not None else "trials held out of training"
        )
        out += [
            "",
            f"Validation on {where}; Platt scaling fitted on a separate 10% of the "
            "training trials.",
            "",
        ]
        rel = layout.model("tactile_vision", round2) / "reliability.png"
        if rel.is_file():
            out += [f"![reliability of tactile_vision, {title}]({rel.relative_to(run)})", ""]
    return out


def _min_force_section(run: Path) -> list[str]:
    folder = RunLayout(run).min_force
    md = folder / "min_force.md"
    if not md.is_file():
        return []
    out = ["## Minimum-force grasps", "", md.read_text(), ""]
    hist = folder / "min_force_hist.png"
    if hist.is_file():
        out += [f"![force of the successful grasps per objective]({hist.relative_to(run)})", ""]
    return out


ANALYSES = (
    ("force_sweep", "Predicted success against grasp force"),
    ("height_sweep", "Predicted success against height change"),
    ("action_histograms", "Regrasps chosen in successful grasps"),
    ("move_down", "Where the model wants to move down"),
)


def _analyses_section(run: Path) -> list[str]:
    folder = RunLayout(run).analyses
    path = folder / "analyses.json"
    if not path.is_file():
        return []
    numbers = json.loads(path.read_text())
    out = ["## What the model learned", ""]
    facts = []
    if "force_sweep" in numbers:
        facts.append(
            f"{numbers['force_sweep']['fraction_rising']:.0%} of held-out contact "
            "states are predicted more successful at 25 N than at 4 N"
        )
    if "height_sweep" in numbers:
        facts.append(
            f"{numbers['height_sweep']['fraction_prefer_down']:.0%} prefer moving "
            "2 cm down to 2 cm up"
        )
    if "action_histograms" in numbers:
        facts.append(
            f"{numbers['action_histograms']['fraction_dz_at_max_down']:.0%} of the "
            "z-motions the tactile+vision policy executed in its successful grasps "
            "were at the maximum -2 cm (the paper: almost 50%)"
        )
    if "move_down" in numbers:
        facts.append(
            f"the no_pose model predicts a gain from moving down for "
            f"{numbers['move_down']['fraction_positive']:.0%} of held-out contact "
            "states"
        )
    if facts:
        out += ["; ".join(facts) + ".", ""]
    for name, title in ANALYSES:
        if (folder / f"{name}.png").is_file():
            out += [f"![{title}]({(folder / f'{name}.png').relative_to(run)})", ""]
    return out


def _comparison(run: Path) -> list[str]:
    """One sentence per object set comparing the policies' set averages."""
    out = []
    for set_dir in sorted(p for p in RunLayout(run).table2.glob("*") if p.is_dir()):
        avg = {}
        for name in POLICY_ORDER:
            m = set_dir / name / "metrics.json"
            if m.is_file():
                avg[name] = json.loads(m.read_text())["overall"]["set_average"]
        if len(avg) > 1:
            ranked = sorted(avg.items(), key=lambda kv: -kv[1])
            text = " > ".join(f"{n} {v:.0%}" for n, v in ranked)
            out.append(f"- `{set_dir.name}`: {text}")
    return ["## In short", "", "Set averages, best first:", "", *out, ""] if out else []


def _learning_curve_section(run: Path) -> list[str]:
    """Regret, ranking AUC and Table 2 against minutes of collection, where the run has them."""
    from regrasp.evaluate import learning_curve

    if not learning_curve.is_source(run):
        return []
    curves = learning_curve.curves_of([run])
    if not any(p.get("table2") is not None for points in curves.values() for p in points):
        return []  # nothing evaluated yet
    png = learning_curve.plot(curves, RunLayout(run).learning_curve)
    return [
        "## Learning curve",
        "",
        "Against the minutes of collection on 2 cores: the oracle's first-choice regret "
        "and within-state ranking AUC, and Table 2 with the paper's recipe (means of easy "
        "and hard; the cylinder baseline as a line).",
        "",
        learning_curve.markdown(curves),
        f"![regret, ranking AUC and Table 2 against minutes]({png.relative_to(run)})",
        "",
    ]


def build_markdown(run: Path) -> str:
    run = Path(run)
    layout = RunLayout(run)
    parts = [f"# regrasp report: `{run}`", ""]
    parts += headline_section(run)
    parts += _results_section(run)
    parts += _demo_section(run)
    parts += _comparison(run)
    datasets = layout.datasets()
    if datasets:
        from regrasp.data.summary import format_summary, summarize

        parts += ["## Dataset", ""]
        for data in datasets:
            summary = format_summary(summarize(data)).splitlines()[:3]  # not the per object
            parts += [f"`{data.name}`:", "", "```", *summary, "```", ""]
        if layout.dataset_grid.is_file():
            parts += [
                f"![examples: front camera, both GelSights ({CHANGE_LABEL})]"
                f"({layout.dataset_grid.relative_to(run)})",
                "",
                f"Each example: the front camera, then each GelSight's {CHANGE_LABEL} "
                f"(white: {255 / DISPLAY_GAIN:.0f} grey levels of change or more).",
                "",
            ]
    parts += _models_section(run)
    table1 = layout.crossval / "table1.md"
    if table1.is_file():
        parts += ["## Predicting grasp outcomes (Table 1)", "", table1.read_text(), ""]
        diagrams = sorted(layout.crossval.glob("tactile_vision/fold*/reliability.png"))
        if diagrams:
            rel = diagrams[0].relative_to(run)
            parts += [f"![reliability, tactile + vision, {rel.parent.name}]({rel})", ""]
    parts += _table2_sections(run)
    parts += _learning_curve_section(run)
    parts += _min_force_section(run)
    parts += _analyses_section(run)
    if layout.episode_video.is_file():
        parts += [
            "## A recorded episode",
            "",
            "![tactile_vision policy grasping green_tea_cup: front camera and both "
            f"GelSights ({CHANGE_LABEL})]"
            f"({layout.episode_video.relative_to(run)})",
            "",
        ]
    if len(parts) == 2:
        raise FileNotFoundError(
            f"{run}: nothing to report (no data/, crossval/, table2/ or learning curve)"
        )
    return "\n".join(parts)


def write_report(run: str | Path) -> tuple[Path, Path]:
    run = Path(run)
    if not run.is_dir():
        raise FileNotFoundError(f"{run}: no such run folder")
    md = build_markdown(run)
    layout = RunLayout(run)
    fileio.write_text(layout.report_md, md)
    fileio.write_text(layout.report_html, markdown_to_html(md, f"regrasp report {run}"))
    return layout.report_md, layout.report_html
