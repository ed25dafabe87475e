"""`regrasp recipe`: every stage in order (a collection branched per state, on-policy rounds
reached by the previous model, models trained on all the data so far), kept on a rerun, and
refused at another scale or in another world."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from tests.conftest import TEST_OBJECTS

from regrasp.data.shards import read_collection
from regrasp.pipeline.recipe import (
    META_FILE,
    SUMMARY_FILE,
    TABLE2_FILE,
    RecipeScale,
    run_recipe,
)
from regrasp.sim.config import with_world

TOY = RecipeScale(
    "toy",
    states0=6,
    round_states=2,
    rounds=1,
    iterations=2,
    final_iterations=3,
    branches=2,
    preset="tiny",
    folds=2,
    workers=1,
    objects=str(TEST_OBJECTS),
    oracle_actions=3,
)
SETS = (str(TEST_OBJECTS),)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("recipe") / "run"
    model = run_recipe(out, TOY, progress=False, log=lambda line: None, grasps=1, sets=SETS)
    return out, model


def test_the_stages_run_in_order_on_all_the_data_so_far(built):
    out, model = built
    assert model == out / "models" / "student" and (model / "checkpoint.pt").is_file()
    first, second = (read_collection(out / f"data_r{r}")["collect_config"] for r in (0, 1))
    assert first["branches"] == second["branches"] == 2
    assert first["seed"] == 11 and second["seed"] == 12 and first.get("on_policy") is None
    assert second["on_policy"]["checkpoint"] == str(out / "models" / "r0")
    assert first["sim"]["open_loop"]["world"] == "realistic"  # the default world
    for r, iterations in ((0, 2), (1, 3)):
        metrics = json.loads((out / "models" / f"r{r}" / "metrics.json").read_text())
        assert metrics["iterations"] == iterations
    splits = json.loads((model / "splits.json").read_text())
    assert {str(out / "data_r0"), str(out / "data_r1")} <= set(map(str, splits["data"]))
    stages = json.loads((out / META_FILE).read_text())["stages"]
    assert list(stages)[:6] == [
        *("collect_r0", "train_r0", "collect_r1", "train_r1"),
        *("train_teacher", "train_student"),
    ]
    teacher, student = out / "models" / "teacher", out / "models" / "student"
    assert json.loads((teacher / "config.json").read_text())["data"] == splits["data"]
    taught = json.loads((student / "config.json").read_text())["train"]
    assert taught["teacher"] == str(teacher) and taught["iterations"] == 3
    summary = (out / SUMMARY_FILE).read_text()
    assert "models/r1" in summary and "models/student" in summary and "in all" in summary


def test_a_rerun_keeps_every_stage_and_another_scale_or_world_is_refused(built):
    out, _ = built
    before = {p: p.stat().st_mtime_ns for p in out.rglob("metrics.json")}
    logs: list[str] = []
    run_recipe(out, TOY, progress=False, log=logs.append)
    assert logs and all("kept" in line for line in logs)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("metrics.json")} == before
    with pytest.raises(FileExistsError, match="another run folder"):
        run_recipe(out, replace(TOY, rounds=2), progress=False)
    with pytest.raises(FileExistsError, match="another world"):
        run_recipe(out, TOY, sim=with_world(None, "ideal"), progress=False)


def test_the_measurement_pairs_the_model_with_vision_and_the_cylinder(built, capsys):
    from regrasp.cli.main import main

    out, model = built
    stem = TEST_OBJECTS.stem
    table2 = (out / TABLE2_FILE).read_text()
    assert f"| {stem} |" in table2 and "recipe minus cylinder" in table2 and "replay" in table2
    for policy, recipe in (
        ("recipe", "paper"),
        ("recommended", "recommended"),
        ("vision", "paper"),
    ):
        config = json.loads((out / "table2" / policy / stem / "config.json").read_text())
        assert config["world"] == "realistic" and config["trials"] == 1
        assert config["recipe"] == recipe and config["policy_config"] is not None
    assert json.loads((out / "table2" / "recipe" / stem / "config.json").read_text())[
        "checkpoint"
    ] == str(out / "models" / "r1")
    d = json.loads((out / "table2" / f"recipe_minus_cylinder_{stem}.json").read_text())
    assert d["placements"] == 6 and d["unpaired_episodes"] == 0
    capsys.readouterr()
    recipe, cylinder = (out / "table2" / p / stem for p in ("recipe", "cylinder"))
    assert main(["compare", str(recipe), str(cylinder)]) == 0  # the CLI agrees
    assert f"{100 * d['difference']:+.1f} points" in capsys.readouterr().out
    for policy, checkpoint in (("student", "student"), ("ceiling", "teacher")):
        config = json.loads((out / "table2" / policy / stem / "config.json").read_text())
        assert config["checkpoint"] == str(out / "models" / checkpoint)
    for pair in ("student_minus_cylinder", "student_minus_vision", "ceiling_minus_cylinder"):
        assert (out / "table2" / f"{pair}_{stem}.json").is_file()
    assert "student minus cylinder" in table2 and "student replay" in table2
    student = json.loads((out / "oracle_student" / "oracle_config.json").read_text())["config"]
    assert student["checkpoint"] == str(out / "models" / "student")
    saved = json.loads((out / "oracle" / "oracle_config.json").read_text())["config"]
    assert saved["checkpoint"] == str(out / "models" / "r1") and saved["actions"] == 3
    assert saved["world"] == "realistic"
