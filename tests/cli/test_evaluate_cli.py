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
