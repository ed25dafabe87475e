"""`regrasp train` and `regrasp crossval` from the command line, and their errors."""

from __future__ import annotations

import json

from regrasp.cli.main import main


def test_train_cli_end_to_end(small_dataset, tmp_path, capsys):
    out = tmp_path / "m"
    args = [
        "train",
        str(small_dataset),
        "--variant",
        "vision",
        "--preset",
        "tiny",
        "--iterations",
        "3",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main(args) == 0
    assert "vision (tiny): validation accuracy" in capsys.readouterr().out
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["variant"] == "vision" and metrics["iterations"] == 3
    assert main(args) == 2  # a second run into the same folder needs --resume
    assert "--resume is needed to continue" in capsys.readouterr().err


def test_train_cli_bad_input(small_dataset, tmp_path, capsys):
    assert main(["train", str(tmp_path / "none"), "--out", str(tmp_path / "o")]) == 2
    assert "no such dataset folder" in capsys.readouterr().err
    args = ["train", str(small_dataset), "--preset", "tiny", "--out", str(tmp_path / "o")]
    assert main([*args, "--folds", "3"]) == 2
    assert "--folds and --fold go together" in capsys.readouterr().err
    assert main([*args, "--pretrained", str(tmp_path / "w.pth")]) == 2
    assert "no such file (pretrained weights)" in capsys.readouterr().err
    assert main([*args, "--iterations", "0"]) == 2
    assert "--iterations must be at least 1" in capsys.readouterr().err
    assert not (tmp_path / "o" / "checkpoint.pt").exists()


def test_crossval_cli(small_dataset, tmp_path, capsys):
    out = tmp_path / "cv"
    args = [
        "crossval",
        str(small_dataset),
        "--folds",
        "2",
        "--preset",
        "tiny",
        "--out",
        str(out),
        "--variants",
        "tactile",
        "--iterations",
        "2",
        "--no-progress",
    ]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "Tactile (+ action)" in printed and "79.34% ± 0.66%" in printed
    assert {p.name for p in out.iterdir()} >= {"table1.md", "table1.csv", "crossval.json"}
    assert main([*args[:3], "1", *args[4:]]) == 2
    assert "--folds must be at least 2" in capsys.readouterr().err


def test_train_on_two_folders(small_dataset, tmp_path, capsys):
    import shutil

    second = tmp_path / "round2"
    shutil.copytree(small_dataset, second)
    out = tmp_path / "m2"
    assert (
        main(
            [
                "train",
                str(small_dataset),
                str(second),
                "--variant",
                "tactile",
                "--preset",
                "tiny",
                "--iterations",
                "2",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    m = json.loads((out / "metrics.json").read_text())
    one = 18  # the fixture's 6 trials x 3 examples
    assert m["n_train"] + m["n_calib"] + m["n_val"] == 2 * one
    config = json.loads((out / "config.json").read_text())
    assert config["data"] == [str(small_dataset), str(second)]
    capsys.readouterr()
    twice = ["train", str(small_dataset), str(small_dataset), "--out", str(tmp_path / "x")]
    assert main(twice) == 2
    assert "given twice" in capsys.readouterr().err


def test_analyze_and_demo_bad_input(tmp_path, capsys):
    assert main(["analyze", "--out", str(tmp_path / "a")]) == 2
    assert "nothing to analyse" in capsys.readouterr().err
    assert main(["analyze", "--model", str(tmp_path / "none"), "--out", str(tmp_path / "a")]) == 2
    assert "no training config" in capsys.readouterr().err
    assert not (tmp_path / "a" / "analyses.json").exists()
