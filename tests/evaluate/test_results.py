"""`regrasp results`: the tables come from the run folders (figures, recipe, provenance), and
a folder without results is refused in one line."""

from __future__ import annotations

import json

from conftest import TEST_OBJECTS
from regrasp.cli.main import main


def test_results_table_is_made_from_the_evaluation_folders(tmp_path, capsys, tiny_model):
    cyl, learned = tmp_path / "runs" / "cyl", tmp_path / "runs" / "rec"
    base = ["evaluate", "--objects", str(TEST_OBJECTS), "--trials", "1", "--no-progress"]
    assert main([*base, "--policy", "cylinder", "--out", str(cyl)]) == 0
    args = ["--policy", "learned", "--checkpoint", str(tiny_model), "--recipe", "recommended"]
    assert main([*base, *args, "--max-regrasps", "1", "--out", str(learned)]) == 0
    capsys.readouterr()
    table = tmp_path / "results.md"
    assert main(["results", str(tmp_path / "runs"), "--out", str(table)]) == 0
    printed = capsys.readouterr().out
    assert printed == table.read_text()
    rows = [line for line in printed.splitlines() if line.startswith(f"| {TEST_OBJECTS} |")]
    assert len(rows) == 2  # the learned policy first, as the paper's table orders them
    m = json.loads((cyl / "metrics.json").read_text())["overall"]
    assert f"| cylinder | - | **{m['set_average']:.1%}** [" in rows[1]
    assert f"| {m['trials']} | {m['mean_regrasps']:.2f} | {m['mean_force_n']:.1f} N |" in rows[1]
    # changed from the recipe (--max-regrasps 1): not called the recipe it started from
    assert "| tactile_vision | custom |" in rows[0]
    config = json.loads((learned / "config.json").read_text())
    assert config["policy_config"]["max_regrasps"] == 1 and config["recipe"] == "recommended"
    p = config["provenance"]
    assert f"`{p['command']}` at commit {p['commit']}" in printed
    assert p["command"].startswith("regrasp evaluate") and "--recipe recommended" in p["command"]


def test_results_refuses_a_folder_without_results(tmp_path, capsys):
    assert main(["results", str(tmp_path)]) == 2
    assert "no evaluation or minimum-force results" in capsys.readouterr().err
    assert main(["results", str(tmp_path / "missing")]) == 2
    assert "no such run folder" in capsys.readouterr().err
