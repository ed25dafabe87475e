"""`regrasp evaluate`: outputs, and clear errors that write nothing."""

from __future__ import annotations

import json
from pathlib import Path

from regrasp.cli.main import main

TEST_OBJECTS = str(Path(__file__).parents[1] / "fixtures" / "test_objects.yaml")


def test_evaluate_cylinder_writes_table2(tmp_path, capsys):
    out = tmp_path / "ev"
    assert main(["evaluate", "--objects", TEST_OBJECTS, "--policy", "cylinder", "--trials", "1",
                 "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    assert "Table 2, reproduced" in capsys.readouterr().out
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["overall"]["trials"] == 6
    for key in ("trials", "successes", "success_rate", "mean_regrasps", "mean_force_n"):
        assert key in metrics["overall"] and key in metrics["per_object"]["cup"]
    assert (out / "table2.csv").is_file() and (out / "config.json").is_file()


def test_evaluate_bad_input(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["evaluate", "--objects", "nope", "--policy", "cylinder", "--out", str(out)]) == 2
    assert "unknown object set 'nope'" in capsys.readouterr().err
    assert main(["evaluate", "--policy", "learned", "--out", str(out)]) == 2
    assert "needs --checkpoint" in capsys.readouterr().err
    assert main(["evaluate", "--policy", "learned", "--checkpoint", str(tmp_path / "x"),
                 "--out", str(out)]) == 2  # fmt: skip
    assert "no such checkpoint" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("objects: [")
    assert main(["evaluate", "--objects", str(bad), "--policy", "cylinder", "--out", str(out)]) == 2
    assert "not valid YAML" in capsys.readouterr().err
    assert not out.exists()


def test_min_force_experiment(small_dataset, tmp_path, capsys):
    from regrasp.train.loop import TRAIN_PRESETS, train

    model = tmp_path / "m"
    cfg = TRAIN_PRESETS["tiny"].__class__(**{**TRAIN_PRESETS["tiny"].__dict__, "iterations": 2})
    train(small_dataset, model, "tactile_vision", "tiny", cfg, progress=False)
    out = tmp_path / "mf"
    args = ["min-force", "--checkpoint", str(model), "--objects", TEST_OBJECTS, "--object",
            "cup", "--trials", "2", "--out", str(out), "--threshold", "0.0"]  # fmt: skip
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "| max_success |" in printed and "| min_force |" in printed and "94/100" in printed
    result = json.loads((out / "min_force.json").read_text())
    assert result["max_success"]["trials"] == 2 and (out / "min_force_hist.png").is_file()
    # with every candidate above the threshold, min_force must take the least force
    assert result["min_force"]["successes"] >= 1  # a 215 g cup at mu 0.8 holds at 4 N
    assert all(f == 4.0 for f in result["min_force"]["forces_n"])
    assert main([*args[:6], "teapot", *args[7:]]) == 2
    assert "no object named 'teapot'" in capsys.readouterr().err
