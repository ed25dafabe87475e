"""`regrasp demo` end to end at a toy scale: every stage's output, the report, and a re-run
that keeps what is done."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import pytest
from tests.pipeline.test_recipe import TOY as RECIPE_TOY

from regrasp.data.shards import read_collection
from regrasp.pipeline.demo import EVALUATIONS, SCALES, DemoScale, run_demo
from regrasp.policy.config import RECIPES
from regrasp.sim.config import with_world

TOY = DemoScale(
    name="toy",
    train_trials=30,
    preset="tiny",
    iterations=30,
    no_pose_iterations=20,
    folds=5,
    easy_objects=("green_tea_cup",),
    hard_objects=("marker",),
    eval_trials=1,
    min_force_trials=1,
    on_policy_trials=6,
    workers=2,
)


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "run"
    logs: list[str] = []
    page = run_demo(out, TOY, progress=False, log=logs.append)
    return out, page, logs


def test_every_stage_writes_its_output(demo_run):
    out, page, logs = demo_run
    assert page == out / "report.html"
    for path in (
        "data/COMPLETE",
        "dataset_grid.png",
        "episode.gif",
        "min_force/min_force.md",
        "min_force/min_force_hist.png",
        "analyses/force_sweep.png",
        "analyses/height_sweep.png",
        "analyses/action_histograms.png",
        "analyses/move_down.png",
    ):
        assert (out / path).is_file(), path
    for variant in ("tactile_vision", "vision", "no_pose"):
        m = json.loads((out / "models" / variant / "metrics.json").read_text())
        assert m["fold"] == 0 and m["folds"] == 5  # validated on objects it never saw
    for set_name in ("easy", "hard", "hard_round2"):
        for policy, recipe in EVALUATIONS:
            folder = (
                out / "table2" / set_name / (policy + ("" if recipe == "paper" else "_" + recipe))
            )
            m = json.loads((folder / "metrics.json").read_text())
            config = json.loads((folder / "config.json").read_text())
            assert m["overall"]["trials"] == 1 and config["recipe"] == recipe
            expected = None if policy == "cylinder" else RECIPES[recipe].to_dict()
            assert config["policy_config"] == expected and config["provenance"]["commit"]
    on_policy = json.loads((out / "data_on_policy" / "collection.json").read_text())
    assert on_policy["collect_config"]["on_policy"]["checkpoint"].endswith(
        "models/tactile_vision/checkpoint.pt"
    )
    for variant in ("tactile_vision", "vision"):  # retrained on both rounds
        config = json.loads((out / "models_round2" / variant / "config.json").read_text())
        assert config["data"] == [str(out / "data"), str(out / "data_on_policy")]
    stages = json.loads((out / "demo.json").read_text())["stages"]
    expected = {
        "collect",
        "example images",
        "collect on-policy",
        "minimum force",
        "analyses",
        "record an episode",
        *(f"train {v}" for v in ("tactile_vision", "vision", "no_pose")),
    }
    expected |= {
        f"evaluate {s} {p}{'' if r == 'paper' else '_' + r}"
        for s in ("easy", "hard")
        for p, r in EVALUATIONS
    }
    assert expected <= set(stages)  # every stage ran and was timed
    assert sum(s["seconds"] for s in stages.values()) > stages["collect"]["seconds"] > 0
    moves = json.loads((out / "analyses" / "analyses.json").read_text())["move_down"]
    gains = [e["gain"] for e in moves["examples"]]
    most = [g for g, e in zip(gains, moves["examples"], strict=True) if e["which"] == "most"]
    least = [g for g, e in zip(gains, moves["examples"], strict=True) if e["which"] == "least"]
    assert min(most) >= max(least)


def test_report_shows_tables_figures_and_the_episode(demo_run):
    out, page, _ = demo_run
    md = (out / "report.md").read_text()
    assert md.index("## Results: the paper's and ours") < md.index("Demo at scale **toy**")
    results = md[md.index("## Results") : md.index("Demo at scale")]
    for row in (
        "| easy | tactile_vision | paper |",
        "| easy | tactile_vision | recommended |",
        "| hard | vision | paper |",
        "| hard | cylinder | - |",
        "| green_tea_cup | min_force |",
    ):
        assert row in results, row
    for heading in (
        "Demo at scale **toy**",
        "## In short",
        "## Dataset",
        "## Trained models (first round)",
        "Grasping the `easy` objects",
        "Grasping the `hard` objects",
        "## Minimum-force grasps",
        "## Trained models (after on-policy round)",
        "(Table 2, models retrained with the on-policy data)",
        "## What the model learned",
        "## A recorded episode",
    ):
        assert heading in md, heading
    html = page.read_text()
    for src in ("episode.gif", "analyses/move_down.png", "models/tactile_vision/reliability.png"):
        assert f'src="{src}"' in html and (out / src).is_file()


def test_rerun_keeps_finished_stages_and_refuses_another_scale(demo_run):
    out, _, _ = demo_run
    before = {p: p.stat().st_mtime_ns for p in out.rglob("metrics.json")}
    logs: list[str] = []
    run_demo(out, TOY, progress=False, log=logs.append)
    assert all("kept" in line for line in logs)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("metrics.json")} == before
    with pytest.raises(FileExistsError, match="another run folder"):
        run_demo(out, replace(TOY, eval_trials=2), progress=False, log=logs.append)
    with pytest.raises(FileExistsError, match="another world"):
        run_demo(out, TOY, progress=False, log=logs.append, sim=with_world(None, "ideal"))
    with pytest.raises(ValueError, match="scale must be one of"):
        run_demo(out, "huge")
    assert set(SCALES) == {"small", "paper", "paper-cpu"}
    # the paper's sizes on two cores: its data, schedule, objects and rounds, the cpu network
    cpu, paper = SCALES["paper-cpu"], SCALES["paper"]
    assert cpu.preset == "cpu" and cpu.iterations == 9000
    assert (
        replace(cpu, name="paper", preset="paper", iterations=None, no_pose_iterations=None)
        == paper
    )


# ``small`` builds on the recipe: its data and tactile+vision model, then the same stages
TOY_RECIPE = replace(
    TOY,
    name="toy-recipe",
    train_trials=0,
    on_policy_trials=0,
    no_pose_iterations=10,
    folds=2,
    recipe=replace(RECIPE_TOY, objects="train"),  # the recipe's toy, on the demo's objects
    evaluations=(("tactile_vision", "paper"), ("vision", "paper"), ("cylinder", "paper")),
)


def test_the_small_scale_is_the_recipe_and_its_report_says_whether_it_wins(tmp_path):
    out = tmp_path / "run"
    run_demo(out, TOY_RECIPE, progress=False, log=lambda line: None)
    first, second = (read_collection(out / f"data_r{r}")["collect_config"] for r in (0, 1))
    assert first["branches"] == 2 and second["on_policy"]["checkpoint"] == str(out / "models/r0")
    model = json.loads((out / "models" / "tactile_vision" / "metrics.json").read_text())
    assert model["iterations"] == 3  # the recipe's last model is the demo's
    vision = json.loads((out / "models" / "vision" / "config.json").read_text())
    assert vision["data"] == [str(out / "data_r0"), str(out / "data_r1")]
    assert (
        not (out / "data").exists()
        and not (out / "table2" / "easy" / "tactile_vision_recommended").exists()
    )
    md = (out / "report.md").read_text()
    head = md[: md.index("## Results")]
    assert "## The learned policy against the cylinder baseline" in head
    verdict = r"(\*\*wins\*\*|\*\*loses\*\*|is \*\*level\*\*|cannot be compared) on easy"
    assert re.search(r"tactile\+vision model, against the cylinder baseline, " + verdict, head)
    assert "| hard |" in head and "94.0% / 63.2% / 75.9%" in head  # beside the paper's
    assert "the recipe at its `toy` scale" in md and "`data_r1`:" in md
    assert SCALES["small"].recipe == "demo" and SCALES["small"].easy_objects is None
