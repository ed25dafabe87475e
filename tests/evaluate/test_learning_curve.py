"""The learning curve's points from equal-budget and on-policy-rounds folders, and its report."""

from __future__ import annotations

import json

import pytest

from regrasp.errors import ConfigError
from regrasp.evaluate.episode import Episode
from regrasp.evaluate.learning_curve import curves_of, markdown, plot
from regrasp.evaluate.table2 import aggregate
from regrasp.pipeline.report import write_report


def _table2(folder, held: dict[str, int]) -> None:
    """table2 metrics per set: ``held`` of 4 grasps of one object held."""
    for set_name, n in held.items():
        d = folder / set_name
        d.mkdir(parents=True)
        episodes = [Episode("cup", i < n, 0, 10.0, False) for i in range(4)]
        (d / "metrics.json").write_text(json.dumps(aggregate(episodes)))


def _oracle(folder, regret: dict[str, float], auc: dict[str, float]) -> None:
    folder.mkdir(parents=True)
    sets = {s: {"regret": regret[s], "ranking_auc": auc[s]} for s in regret}
    (folder / "oracle.json").write_text(json.dumps({"sets": sets}))


def _budget_folder(tmp_path):
    b = tmp_path / "budget"
    b.mkdir()
    (b / "budget.json").write_text(json.dumps({"scale": 2}))
    _oracle(b / "oracle_k1", {"easy": 0.3, "hard": 0.1}, {"easy": 0.6, "hard": 0.8})
    _table2(b / "table2_k1", {"easy": 1, "hard": 3})  # 25% and 75%
    _oracle(b / "oracle_k4_onpolicy", {"easy": 0.0, "hard": 0.2}, {"easy": 0.9, "hard": 0.7})
    _table2(b / "table2_k4_onpolicy", {"easy": 4, "hard": 2})
    (b / "k4_onpolicy.collect.log").write_text("collected 120 states in 180 s\n")
    _table2(b / "table2_cylinder", {"easy": 4, "hard": 3})
    _table2(b / "table2_k16", {"easy": 0})  # evaluated but never replayed: no point
    return b


def test_budget_folder_points_are_means_of_easy_and_hard(tmp_path):
    curves = curves_of([_budget_folder(tmp_path)])
    assert sorted(curves) == ["cylinder", "k1", "k4_onpolicy"]
    (k1,) = curves["k1"]
    assert k1["minutes"] == pytest.approx(4.6)  # scale 2 x 2.3 min
    assert k1["table2"] == pytest.approx(0.5)
    assert k1["regret"] == pytest.approx(0.2) and k1["ranking_auc"] == pytest.approx(0.7)
    (onpolicy,) = curves["k4_onpolicy"]
    assert onpolicy["minutes"] == pytest.approx(4.6 + 3.0)  # plus its round's 180 s
    assert onpolicy["table2"] == pytest.approx(0.75) and onpolicy["regret"] == pytest.approx(0.1)
    assert curves["cylinder"] == [{"minutes": pytest.approx(4.6), "table2": pytest.approx(0.875)}]


def test_rounds_folder_accumulates_collection_minutes(tmp_path):
    r = tmp_path / "rounds"
    r.mkdir()
    timing = {"collect_r0": 600.0, "collect_r1": 120.0, "train_r0": 999.0, "total_s": 1719.0}
    (r / "timing.json").write_text(json.dumps(timing))
    _table2(r / "table2_r1", {"easy": 2, "hard": 4})
    _oracle(r / "oracle_r1", {"easy": 0.1, "hard": 0.3}, {"easy": 0.7, "hard": 0.9})
    _table2(r / "table2_cylinder", {"easy": 4, "hard": 4})
    curves = curves_of([r])
    r0, r1 = curves["onpolicy_rounds"]
    assert r0 == {"minutes": pytest.approx(10.0), "table2": None}  # not evaluated
    assert r1["minutes"] == pytest.approx(12.0) and r1["table2"] == pytest.approx(0.75)
    assert r1["regret"] == pytest.approx(0.2) and r1["ranking_auc"] == pytest.approx(0.8)
    assert curves["cylinder_rounds"] == [{"minutes": pytest.approx(12.0), "table2": 1.0}]


def test_points_files_merge_with_folders_sorted_by_minutes(tmp_path):
    points = tmp_path / "points.json"
    points.write_text(json.dumps({"k1": [{"minutes": 30.0, "table2": 0.6}]}))
    curves = curves_of([points, _budget_folder(tmp_path)])
    assert [p["minutes"] for p in curves["k1"]] == [pytest.approx(4.6), 30.0]
    table = markdown(curves)
    assert "| k1 | 4.6 | 20.0 | 0.70 | 50.0 |" in table
    assert "| k1 | 30.0 | - | - | 60.0 |" in table
    png = plot(curves, tmp_path / "fig" / "curve.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "content, message",
    [("{not json", "cannot be read as JSON"), ('{"k1": 3}', "a list of points")],
)
def test_bad_points_file_is_refused_by_name(tmp_path, content, message):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    with pytest.raises(ConfigError, match=message):
        curves_of([bad])


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("budget.json", "{}", "scale must be a positive number"),
        ("budget.json", '{"scale": true}', "scale must be a positive number"),
        ("timing.json", "{trunc", "timing.json: cannot be read as JSON"),
    ],
)
def test_bad_folder_files_are_refused_by_name(tmp_path, name, content, message):
    (tmp_path / name).write_text(content)
    with pytest.raises(ConfigError, match=message):
        curves_of([tmp_path])


def test_a_folder_of_neither_kind_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="neither a points .json nor a folder"):
        curves_of([tmp_path])


def test_report_of_a_budget_folder_has_the_curve(tmp_path):
    b = _budget_folder(tmp_path)
    md, _ = write_report(b)
    text = md.read_text()
    assert "## Learning curve" in text and "| k4_onpolicy | 7.6 | 10.0 | 0.80 | 75.0 |" in text
    assert "](learning_curve.png)" in text and (b / "learning_curve.png").is_file()


def test_budget_folder_with_nothing_evaluated_has_nothing_to_report(tmp_path):
    b = tmp_path / "budget"
    b.mkdir()
    (b / "budget.json").write_text(json.dumps({"scale": 1}))
    with pytest.raises(FileNotFoundError, match="nothing to report"):
        write_report(b)
