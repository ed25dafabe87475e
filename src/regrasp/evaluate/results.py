"""Results tables made from run folders, not copied by hand (``regrasp results RUN_DIR...``).

An evaluation folder (``metrics.json`` and the ``config.json`` that ``evaluate`` and the demo
write beside it) becomes one row of the Table 2 summary: object set, policy, recipe, the set
average with the Wilson 95% interval of the pooled grasps, grasps, regrasps, force, the
paper's figure, and a note naming the command, commit, date and CPU that made it. A
minimum-force folder (``min_force.json``) gives a row per objective. Folders are searched
recursively, so a demo's run folder gives all of its tables.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from regrasp.errors import RegraspError
from regrasp.evaluate.min_force import PAPER as PAPER_MIN_FORCE
from regrasp.evaluate.run import CONFIG_FILE
from regrasp.evaluate.table2 import PAPER_TABLE2
from regrasp.policy.config import PolicyConfig, recipe_name

SET_ORDER = ("easy", "hard")
POLICY_ORDER = ("tactile_vision", "vision", "tactile", "cylinder", "random")


def _config(folder: Path) -> dict[str, Any]:
    path = folder / CONFIG_FILE
    return json.loads(path.read_text()) if path.is_file() else {}


def _made_by(config: dict[str, Any], notes: list[str]) -> str:
    """The footnote number of the provenance of ``config`` (added to ``notes`` once)."""
    p = config.get("provenance")
    if not p:
        note = "made without provenance (config.json from before it was recorded)"
    else:
        note = f"`{p['command']}` at commit {p['commit']}, {p['date'][:10]}, {p['cpu']}"
    if note not in notes:
        notes.append(note)
    return f"[{notes.index(note) + 1}]"


def _recipe(config: dict[str, Any], any_objective: bool = False) -> str:
    """The recipe a run's ``policy_config`` is ("custom" when none, "-" without a learned
    policy); with ``any_objective`` the objective is not part of it (min-force runs both
    objectives of one recipe)."""
    if config.get("policy") not in (None, "learned") or not config.get("policy_config"):
        return "-"
    policy = dict(config["policy_config"])
    if any_objective:
        policy["objective"] = PolicyConfig().objective
    return recipe_name(PolicyConfig.from_dict(policy)) or "custom"


def table2_row(folder: Path, notes: list[str]) -> tuple[tuple, str]:
    """(a sort key, the Markdown row) of one evaluation folder."""
    metrics = json.loads((folder / "metrics.json").read_text())
    config = _config(folder)
    ov = metrics["overall"]
    set_name = str(config.get("objects", folder.parent.name))
    policy = config.get("policy_name") or folder.name
    paper = PAPER_TABLE2.get(set_name, {}).get(policy)
    if config.get("round") == 2:
        set_name += " (after the on-policy round)"
    force = "-" if ov["mean_force_n"] != ov["mean_force_n"] else f"{ov['mean_force_n']:.1f} N"
    row = (
        f"| {set_name} | {policy} | {_recipe(config)} | **{ov['set_average']:.1%}** "
        f"[{ov['wilson_low']:.0%}, {ov['wilson_high']:.0%}] | {ov['trials']} | "
        f"{ov['mean_regrasps']:.2f} | {force} | "
        f"{'-' if paper is None else f'{paper:.1f}%'} | {_made_by(config, notes)} |"
    )
    key = (
        (SET_ORDER + (set_name,)).index(set_name),
        set_name,
        (POLICY_ORDER + (policy,)).index(policy),
        _recipe(config) != "paper",
        str(folder),
    )
    return key, row


def min_force_rows(folder: Path, notes: list[str]) -> list[str]:
    result = json.loads((folder / "min_force.json").read_text())
    config = _config(folder)
    recipe = _recipe(config, any_objective=True)
    rows = []
    for objective, r in result.items():
        k, n, f = PAPER_MIN_FORCE.get(objective, (None, None, None))
        paper = "-" if k is None else f"{k}/{n} at {f:.0f} N"
        rows.append(
            f"| {config.get('object', folder.name)} | {objective} | {recipe} "
            f"| {r['successes']}/{r['trials']} [{r['wilson_low']:.0%}, {r['wilson_high']:.0%}] "
            f"| {r['mean_force_n']:.1f} N | {paper} | {_made_by(config, notes)} |"
        )
    return rows


def results_markdown(folders: list[str | Path]) -> str:
    """The Table 2 summary and the minimum-force table of every result under ``folders``."""
    evaluations, min_forces = [], []
    for root in map(Path, folders):
        if not root.is_dir():
            raise RegraspError(f"{root}: no such run folder")
        found = [root] if (root / "metrics.json").is_file() else []
        evaluations += found + sorted(
            p.parent for p in root.rglob("*/metrics.json") if (p.parent / "table2.md").is_file()
        )
        min_forces += sorted(
            p for p in [root, *root.rglob("*")] if (p / "min_force.json").is_file()
        )
    evaluations = [e for e in dict.fromkeys(evaluations) if (e / "table2.md").is_file()]
    if not evaluations and not min_forces:
        raise RegraspError(
            f"{', '.join(map(str, folders))}: no evaluation or minimum-force "
            "results (metrics.json with table2.md, or min_force.json)"
        )
    notes: list[str] = []
    lines = []
    if evaluations:
        rows = sorted(table2_row(e, notes) for e in evaluations)
        lines += [
            "| objects | policy | recipe | success (set average) [Wilson 95%] | grasps | "
            "regrasps | force | paper (real robot) | made by |",
            "|---|---|---|---|---|---|---|---|---|",
            *(r for _, r in rows),
            "",
        ]
    if min_forces:
        lines += [
            "| object | objective | recipe | held [Wilson 95%] | mean force | paper | made by |",
            "|---|---|---|---|---|---|---|",
        ]
        lines += [row for f in dict.fromkeys(min_forces) for row in min_force_rows(f, notes)]
        lines.append("")
    lines += [f"{i}. {note}" for i, note in enumerate(notes, 1)]
    return "\n".join(lines) + "\n"
