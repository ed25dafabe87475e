"""The paired difference of two evaluations: by hand, and refused where placements differ."""

from __future__ import annotations

import json
import math

import pytest

from regrasp.cli.main import main
from regrasp.errors import RegraspError
from regrasp.evaluate.compare import paired_difference, pooled_difference


def _evaluation(folder, outcomes: dict[str, list[int]], seed: int = 0):
    folder.mkdir()
    lines = [
        json.dumps({"object_name": name, "success": bool(s)})
        for name, results in outcomes.items()
        for s in results
    ]
    (folder / "episodes.jsonl").write_text("\n".join(lines) + "\n")
    (folder / "config.json").write_text(json.dumps({"seed": seed, "objects": "easy"}))
    return folder


def test_the_paired_difference_by_hand(tmp_path, capsys):
    a = _evaluation(tmp_path / "a", {"cup": [1, 1, 0], "can": [1, 0]})
    b = _evaluation(tmp_path / "b", {"cup": [0, 1, 0], "can": [0, 0], "box": [1]})
    d = paired_difference(a, b)  # differences 1, 0, 0, 1, 0: box is not in a
    assert d["placements"] == 5 and d["objects_paired"] == 2
    assert d["difference"] == pytest.approx(0.4)
    sd = math.sqrt((2 * 0.6**2 + 3 * 0.4**2) / 4)
    assert d["high"] - d["difference"] == pytest.approx(1.96 * sd / math.sqrt(5))
    assert d["success_a"] == pytest.approx(0.6) and d["success_b"] == pytest.approx(0.2)
    assert main(["compare", str(a), str(b), "--json", str(tmp_path / "d.json")]) == 0
    assert "60.0% against 20.0% over 5 paired placements (2 objects): +40.0 points" in (
        capsys.readouterr().out
    )
    assert json.loads((tmp_path / "d.json").read_text())["difference"] == pytest.approx(0.4)


def test_evaluations_that_placed_differently_are_refused(tmp_path, capsys):
    a = _evaluation(tmp_path / "a", {"cup": [1]})
    b = _evaluation(tmp_path / "b", {"cup": [0]}, seed=1)
    with pytest.raises(RegraspError, match="differ in seed"):
        paired_difference(a, b)
    assert main(["compare", str(a), str(tmp_path)]) == 2
    assert "not an evaluation folder (no episodes.jsonl)" in capsys.readouterr().err


def test_pairs_of_several_trainings_pool_placement_by_placement(tmp_path, capsys):
    a1 = _evaluation(tmp_path / "a1", {"cup": [1, 1, 0]})
    b1 = _evaluation(tmp_path / "b1", {"cup": [0, 1, 0]})
    a2 = _evaluation(tmp_path / "a2", {"cup": [1, 0, 1], "can": [1]})
    b2 = _evaluation(tmp_path / "b2", {"cup": [1, 0, 0], "can": [0]})
    d = pooled_difference([(a1, b1), (a2, b2)])  # per placement (1+0)/2, (0+0)/2, (0+1)/2
    assert d["placements"] == 3 and d["pairs"] == 2 and d["objects_paired"] == 1
    assert d["difference"] == pytest.approx(1 / 3)
    sd = math.sqrt((2 * (0.5 - 1 / 3) ** 2 + (1 / 3) ** 2) / 2)
    assert d["high"] - d["difference"] == pytest.approx(1.96 * sd / math.sqrt(3))
    assert d["success_a"] == pytest.approx(2 / 3) and d["success_b"] == pytest.approx(1 / 3)
    assert pooled_difference([(a1, b1)])["difference"] == paired_difference(a1, b1)["difference"]
    argv = ["compare", str(a1), str(b1), "--and", str(a2), str(b2)]
    assert main(argv) == 0
    assert "(1 objects, the mean of 2 pairs): +33.3 points" in capsys.readouterr().out
    other = _evaluation(tmp_path / "c", {"cup": [1, 1, 1]}, seed=1)
    with pytest.raises(RegraspError, match="differ in seed"):
        pooled_difference([(a1, b1), (other, other)])
