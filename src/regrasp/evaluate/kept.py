"""Results kept in the repository, and the README's tables written from them.

``keep(RUN, DEST)`` copies a run's small result files (figures and the configs that say
what made them: command, commit, date, CPU) into a folder of their own, e.g.
``docs/results/NAME``; nothing big (episodes, checkpoints, data) goes with them. What a
kept folder holds decides the table it becomes (``render``):

- a recipe's measurement (``recipe.json`` and ``table2/``): Table 2 of its model with the
  paper's policy recipe and the recommended one, vision and the cylinder, paired against
  the cylinder, beside the paper's figures; Table 1 of its models; the replay's regret;
- paired comparisons (``A_minus_B_SET.json``, as ``regrasp compare --json`` writes them);
- a minimum-force run (``min_force.json``);
- the learnable ceiling (``teacher/metrics.json``, ``WORLD/teacher|cylinder/SET``): the
  privileged teacher with the paper's planner against the cylinder, in each world.

A Markdown file names a kept folder between ``<!-- results FOLDER -->`` and
``<!-- /results -->``; ``update_markdown`` rewrites every such block from its folder, so a
figure there is its file's (a test holds the README to it).
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import Any

from regrasp.errors import RegraspError
from regrasp.evaluate.min_force import PAPER as PAPER_MIN_FORCE
from regrasp.evaluate.table2 import PAPER_TABLE2
from regrasp.train.crossval import PAPER_TABLE1

# The files a kept folder holds: small figures and the configs beside them
KEPT_NAMES = (
    "metrics.json",
    "config.json",
    "recipe.json",
    "oracle.json",
    "oracle_config.json",
    "min_force.json",
)
MAX_KEPT_BYTES = 256 * 1024  # a figures file larger than this is not a figures file
# In a source checkout: the repository's kept results (absent from an installed package)
KEPT_ROOT = Path(__file__).resolve().parents[3] / "docs" / "results"
FULL_RECIPE = "recipe_full"  # the kept measurement of `regrasp recipe --scale full`
LEFT_BEHIND = ("parts", "data_r")  # oracle parts and collections: what made the figures
BLOCK = re.compile(r"(<!-- results (?P<folder>\S+) -->\n)(?P<body>.*?)(<!-- /results -->)", re.S)
# The recipe measurement's columns (pipeline.measure.MEASURED): folder name, heading
RECIPE_COLUMNS = (
    ("recipe", "tactile+vision, paper's planner"),
    ("recommended", "tactile+vision, recommended recipe"),
    ("vision", "vision, paper's planner"),
    ("cylinder", "cylinder (10 N)"),
    ("student", "student of the teacher, paper's planner"),
    ("ceiling", "teacher (privileged), paper's planner"),
)


# The paired differences a recipe's Table 2 states below it, when kept: (A, B, words)
PAIR_LINES = (
    ("recommended", "cylinder", "The recommended recipe minus the cylinder"),
    ("student", "cylinder", "The student minus the cylinder"),
    ("student", "recipe", "The student minus the paper's network on the same data"),
    ("student", "vision", "The student minus vision"),
)  # the ceiling's own differences are its table's (ceiling_block), not repeated here


def _is_kept(path: Path, run: Path) -> bool:
    rel = path.relative_to(run)
    if any(part.startswith(LEFT_BEHIND) for part in rel.parts[:-1]):
        return False
    return path.name in KEPT_NAMES or bool(re.fullmatch(r".+_minus_.+\.json", path.name))


def keep(run: str | Path, dest: str | Path) -> list[Path]:
    """Copy ``run``'s result files into ``dest`` (which must not exist yet), keeping their
    relative paths; returns the copied files."""
    run, dest = Path(run), Path(dest)
    if not run.is_dir():
        raise RegraspError(f"{run}: no such run folder")
    if dest.exists():
        raise FileExistsError(f"{dest}: already exists; keep into a new folder")
    files = sorted(p for p in run.rglob("*.json") if p.is_file() and _is_kept(p, run))
    if not files:
        raise RegraspError(f"{run}: no result files ({', '.join(KEPT_NAMES)}, *_minus_*.json)")
    big = [p for p in files if p.stat().st_size > MAX_KEPT_BYTES]
    if big:
        raise RegraspError(f"{big[0]}: {big[0].stat().st_size} bytes, too big to keep")
    tmp = dest.with_name(dest.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    for p in files:
        target = tmp / p.relative_to(run)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(p, target)
    tmp.rename(dest)  # all or nothing
    return [dest / p.relative_to(run) for p in files]


def _json(path: Path) -> Any:
    return json.loads(path.read_text())


def _made_by(folder: Path) -> str:
    """What made the figures: the provenance of the configs under ``folder`` (one command in
    full; several by their commits, dates and CPUs)."""
    configs = (_json(path) for path in sorted(folder.rglob("config.json")))
    found = [c["provenance"] for c in configs if c.get("provenance")]
    if not found:
        raise RegraspError(f"{folder}: no config.json says what made these results")
    commands = list(dict.fromkeys(p["command"] for p in found))
    if len(commands) == 1:
        p = found[0]
        return f"`{p['command']}` at commit {p['commit']}, {p['date'][:10]}, {p['cpu']}"
    programs = list(dict.fromkeys(" ".join(c.split()[:2]) for c in commands))

    def each(key: str, width: int | None = None) -> str:
        return ", ".join(dict.fromkeys(p[key][:width] for p in found))

    return (
        f"{len(commands)} runs of `{'`, `'.join(programs)}` at commits {each('commit')}, "
        f"{each('date', 10)}, {each('cpu')} (each run's command: the config.json beside its "
        "figures)"
    )


def _label(set_name: str) -> str:
    return "rule-book" if set_name == "rulebook" else set_name


def _rate(metrics: dict) -> str:
    ov = metrics["overall"]
    return f"{ov['set_average']:.1%} [{ov['wilson_low']:.0%}, {ov['wilson_high']:.0%}]"


def _difference(d: dict) -> str:
    return f"{100 * d['difference']:+.1f} [{100 * d['low']:+.1f}, {100 * d['high']:+.1f}]"


def recorded_rates(folder: Path) -> dict[str, dict[str, float]]:
    """A kept recipe measurement's set averages: ``{set: {policy column: rate}}``."""
    rates: dict[str, dict[str, float]] = {}
    for path in sorted((folder / "table2").glob("*/*/metrics.json")):
        policy, set_name = path.parent.parent.name, path.parent.name
        rates.setdefault(set_name, {})[policy] = _json(path)["overall"]["set_average"]
    return rates


def _paper(set_name: str) -> str:
    paper = PAPER_TABLE2.get(set_name)
    if paper is None:
        return "-"
    return " / ".join(f"{paper[k]:.1f}" for k in ("tactile_vision", "vision", "cylinder"))


def recipe_table2(folder: Path) -> list[str]:
    """Table 2 of a kept recipe measurement: one row per object set."""
    columns = [(c, h) for c, h in RECIPE_COLUMNS if (folder / "table2" / c).is_dir()]
    sets = sorted(p.name for p in (folder / "table2" / "cylinder").iterdir() if p.is_dir())
    sets.sort(key=_set_order)
    grasps = None
    lines = [
        "| objects | " + " | ".join(h for _, h in columns) + " | paper's planner minus the "
        "cylinder [paired 95%] | paper (real robot): tactile+vision / vision / cylinder |",
        "|---" * (len(columns) + 3) + "|",
    ]
    for s in sets:
        cells = []
        for c, _ in columns:
            m = _json(folder / "table2" / c / s / "metrics.json")
            grasps = _json(folder / "table2" / c / s / "config.json")["trials"]
            cells.append(_rate(m))
        d = _json(folder / "table2" / f"recipe_minus_cylinder_{s}.json")
        lines.append(
            f"| {_label(s)} | " + " | ".join(cells) + f" | {_difference(d)} | {_paper(s)} |"
        )
    for a, b, said in PAIR_LINES:
        others = [
            f"{_label(s)} {_difference(_json(path))}"
            for s in sets
            if (path := folder / "table2" / f"{a}_minus_{b}_{s}.json").is_file()
        ]
        if others:
            lines += ["", f"{said}, paired: " + "; ".join(others) + "."]
    n_objects = _json(folder / "table2" / "cylinder" / sets[0] / "metrics.json")["per_object"]
    head = (
        f"Grasp success, the set average of {len(n_objects)} objects at {grasps} grasps "
        "each, the same placements for every policy (Wilson 95%):"
    )
    return [head, "", *lines]


def recipe_table1(folder: Path) -> list[str]:
    """Table 1 of a kept recipe: its models on the training objects they held out."""
    meta = _json(folder / "recipe.json")
    last = f"r{meta['scale']['rounds']}"
    rows = (
        ("tactile + vision (+ action)", last, "tactile_vision"),
        ("vision (+ action)", "vision", "vision"),
        (
            "student: tactile + vision (+ action), taught by the teacher",
            "student",
            "tactile_vision",
        ),
        ("teacher: the simulator's state (+ action)", "teacher", None),
    )
    lines = [
        "| model | accuracy (chance) | ROC-AUC | within-state AUC | paper (real robot) |",
        "|---|---|---|---|---|",
    ]
    for label, model, paper in rows:
        path = folder / "models" / model / "metrics.json"
        if not path.is_file():
            continue
        m = _json(path)
        ours = f"| {label} | {m['val_accuracy']:.1%} ({m['chance']:.1%}) | {m['val_auc']:.3f} | "
        if paper is None:
            lines.append(ours + f"{m['val_within_state_auc']:.3f} | - |")
            continue
        lines.append(
            ours + f"{m['val_within_state_auc']:.3f} | {PAPER_TABLE1[paper][0]:.2f}% "
            f"(chance {PAPER_TABLE1['chance'][0]:.2f}%) |"
        )
    folds = meta["scale"]["folds"]
    head = f"Predicting success on the training objects held out of training (fold 0 of {folds}):"
    return [head, "", *lines]


def _replay_of(folder: Path, name: str) -> str:
    path = folder / name / "oracle.json"
    if not path.is_file():
        return "not run"
    return "; ".join(
        f"{_label(Path(k).stem)}: first choice {v['policy_choice']:.1%}, best of the replayed "
        f"{v['best_of_k']:.1%}, regret {100 * v['regret']:.1f}, ranking AUC {v['ranking_auc']:.3f}"
        for k, v in _json(path)["sets"].items()
    )


def recipe_block(folder: Path) -> list[str]:
    meta = _json(folder / "recipe.json")
    stages = meta["stages"]
    built = ("collect_r", "train_r", "train_teacher", "train_student")  # not the measurement's
    build_s = sum(v["seconds"] for k, v in stages.items() if k.startswith(built))
    which = "collection and training" if "collect_r0" in stages else "training"
    scale, world = meta["scale"]["name"], meta["open_loop"]["world"]
    lifter = "student" if (folder / "table2" / "student").is_dir() else "recipe"
    runs = sorted((folder / "table2" / lifter).glob("*/metrics.json"))
    lifts = [_json(p)["overall"] for p in runs]
    chosen = sum(m["lifts_chosen_held"] for m in lifts), sum(m["lifts_chosen"] for m in lifts)
    forced = sum(m["lifts_forced_held"] for m in lifts), sum(m["lifts_forced"] for m in lifts)
    taught = (folder / "oracle_student").is_dir()
    who, oracle = ("the student", "oracle_student") if taught else ("its model", "oracle")
    replay = f"Counterfactual replay of {who}, one start an object: {_replay_of(folder, oracle)}."
    lines = [
        *recipe_table2(folder),
        "",
        *recipe_table1(folder),
        "",
        f"The recipe at scale `{scale}` in the {world} world; its {which} "
        f"stages recorded {build_s / 60:.1f} min of wall time. "
        f"{'The student with the' if lifter == 'student' else 'The'} paper's planner lifted "
        f"{chosen[1]} grasps it chose ({chosen[0]} held) and {forced[1]} the regrasp limit "
        f"forced ({forced[0]} held). {replay}",
    ]
    return lines


def comparison_block(folder: Path) -> list[str]:
    """A row per paired comparison ``A_minus_B_SET.json``; columns named A and B when every
    comparison pairs the same two."""
    rows = []
    for path in sorted(folder.glob("*_minus_*.json")):
        a, rest = path.stem.split("_minus_", 1)
        b, _, set_name = rest.rpartition("_")
        rows.append((a, b, set_name, _json(path)))
    rows.sort(key=lambda r: _set_order(r[2]))
    same = len({(a, b) for a, b, _, _ in rows}) == 1
    a0, b0 = (rows[0][0], rows[0][1]) if same else ("A", "B")
    lines = [f"| objects | {a0} | {b0} | {a0} minus {b0} [paired 95%] |", "|---|---|---|---|"]
    for a, b, set_name, d in rows:
        na, nb = ("", "") if same else (f"{a} ", f"{b} ")
        lines.append(
            f"| {_label(set_name)} | {na}{d['success_a']:.1%} | {nb}{d['success_b']:.1%} | "
            f"{_difference(d)} ({d['placements']} placements) |"
        )
    return lines


def _set_order(name: str) -> int:
    return ("easy", "hard").index(name) if name in ("easy", "hard") else 2


def ceiling_block(folder: Path) -> list[str]:
    """The learnable ceiling: the teacher (``teacher/metrics.json``) with the paper's planner
    against the cylinder, paired, per world (``WORLD/teacher|cylinder/SET``, ``WORLD/*_minus*``)."""
    worlds = [w for w in ("realistic", "ideal") if (folder / w / "cylinder").is_dir()]
    sets = sorted(
        {p.parent.name for p in (folder / worlds[0] / "cylinder").glob("*/metrics.json")},
        key=_set_order,
    )
    head = "| objects | " + " | ".join(
        f"teacher, {w} | cylinder, {w} | teacher minus cylinder, {w} [paired 95%]" for w in worlds
    )
    lines = [head + " |", "|---" * (1 + 3 * len(worlds)) + "|"]
    lifts = []
    for s in sets:
        cells = []
        for w in worlds:
            t = _json(folder / w / "teacher" / s / "metrics.json")
            c = _json(folder / w / "cylinder" / s / "metrics.json")
            d = _json(folder / w / f"ceiling_minus_cylinder_{s}.json")
            cells += [_rate(t), _rate(c), _difference(d)]
            lifts.append(t["overall"])
        lines.append(f"| {_label(s)} | " + " | ".join(cells) + " |")
    m, grasps = (
        _json(folder / "teacher" / "metrics.json"),
        _json(folder / worlds[0] / "cylinder" / sets[0] / "config.json")["trials"],
    )
    c = m["val_choice"]
    chosen = sum(x["lifts_chosen_held"] for x in lifts), sum(x["lifts_chosen"] for x in lifts)
    forced = sum(x["lifts_forced_held"] for x in lifts), sum(x["lifts_forced"] for x in lifts)
    regrasps = sum(x["mean_regrasps"] for x in lifts) / len(lifts)
    return [
        f"Grasp success, the set average at {grasps} grasps per object, the same placements "
        "for both (Wilson 95%):",
        "",
        *lines,
        "",
        f"The teacher on the training objects held out of its training: accuracy "
        f"{m['val_accuracy']:.1%} (chance {m['chance']:.1%}), ROC-AUC {m['val_auc']:.3f}, "
        f"within-state AUC {m['val_within_state_auc']:.3f}; of a state's "
        f"labelled regrasps its first choice holds {c['first_choice']:.1%}, the best "
        f"{c['best']:.1%}, a random one {c['random']:.1%} (regret {100 * c['regret']:.1f}, "
        f"{c['states']} states). With the paper's planner it made {regrasps:.2f} regrasps an "
        f"episode; it chose {chosen[1]} lifts ({chosen[0]} held), the regrasp limit forced "
        f"{forced[1]} ({forced[0]} held).{_replay(folder)}",
    ]


def _replay(folder: Path) -> str:
    """The teacher's counterfactual replay (``oracle/oracle.json``), or nothing."""
    path = folder / "oracle" / "oracle.json"
    if not path.is_file():
        return ""
    sets = _json(path)["sets"]
    k = _json(folder / "oracle" / "oracle_config.json")["config"]["actions"]
    parts = [
        f"{_label(Path(name).stem)} first choice {v['policy_choice']:.1%}, best of {k} "
        f"{v['best_of_k']:.1%}, regret {100 * v['regret']:.1f}, ranking AUC "
        f"{v['ranking_auc']:.3f}"
        for name, v in sets.items()
    ]
    return " Its counterfactual replay, one start an object: " + "; ".join(parts) + "."


def min_force_block(folder: Path) -> list[str]:
    result, config = _json(folder / "min_force.json"), _json(folder / "config.json")
    parts = []
    for objective, r in result.items():
        k, n, f = PAPER_MIN_FORCE[objective]
        parts.append(
            f"{objective} holds {r['successes']}/{r['trials']} [{r['wilson_low']:.0%}, "
            f"{r['wilson_high']:.0%}] at {r['mean_force_n']:.1f} N (the paper: {k}/{n} at "
            f"{f:.0f} N)"
        )
    return [f"On the {config['object'].replace('_', ' ')}: " + "; ".join(parts) + "."]


def render(folder: str | Path) -> str:
    """The Markdown a kept folder becomes, with what made it."""
    folder = Path(folder)
    if not folder.is_dir():
        raise RegraspError(f"{folder}: no such results folder")
    if (folder / "recipe.json").is_file():
        lines = recipe_block(folder)
    elif (folder / "teacher" / "metrics.json").is_file():
        lines = ceiling_block(folder)
    elif (folder / "min_force.json").is_file():
        lines = min_force_block(folder)
    elif any(folder.glob("*_minus_*.json")):
        lines = comparison_block(folder)
    else:
        raise RegraspError(f"{folder}: neither a recipe, a comparison nor a minimum-force result")
    return "\n".join([*lines, "", f"Made by {_made_by(folder)}."]) + "\n"


def update_markdown(text: str, root: Path) -> tuple[str, list[str]]:
    """``text`` with every results block rewritten from its folder (relative to ``root``);
    and the folders whose block changed."""
    changed: list[str] = []

    def block(match: re.Match) -> str:
        body = render(root / match["folder"])
        if body != match["body"]:
            changed.append(match["folder"])
        return match.group(1) + body + match.group(4)

    return BLOCK.sub(block, text), changed
