"""`regrasp report`: gathers Table 1 and Table 2 into Markdown and HTML."""

from __future__ import annotations

import json

import pytest

from regrasp.evaluate.episode import Episode
from regrasp.evaluate.table2 import aggregate
from regrasp.pipeline.report import markdown_to_html, write_report


def test_report_from_a_run_folder(tmp_path):
    run = tmp_path / "run"
    for policy, ok in (("cylinder", True), ("tactile_vision", False)):
        d = run / "table2" / "easy" / policy
        d.mkdir(parents=True)
        agg = aggregate([Episode("cup", ok, 0, 10.0, False), Episode("cup", True, 1, 8.0, False)])
        (d / "metrics.json").write_text(json.dumps(agg))
    (run / "crossval").mkdir()
    (run / "crossval" / "table1.md").write_text(
        "| Model | Accuracy |\n|---|---|\n| Chance | 50% |\n"
    )
    md, page = write_report(run)
    text = md.read_text()
    assert "Grasping the `easy` objects (Table 2)" in text and "Predicting grasp outcomes" in text
    assert text.index("| tactile_vision |") < text.index("| cylinder |")  # learned first
    assert "94.0%" in text and "75.9%" in text  # the paper's averages beside ours
    head = text[: text.index("Grasping the `easy` objects")]
    assert head.split("\n")[2] == "## The learned policy against the cylinder baseline"
    row = next(line for line in head.splitlines() if line.startswith("| easy |"))
    assert row.startswith("| easy | 50.0% | - | 100.0% | - (0 placements) |")
    assert row.endswith("| 94.0% / 63.2% / 75.9% |")  # the paper's, beside the kept full recipe's
    assert "cannot be compared on easy (0 paired placements)" in head  # no episodes
    html = page.read_text()
    assert html.count("<table>") == 3 and "<th>Model</th>" in html and "<td>Chance</td>" in html


def test_empty_or_missing_run_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such run folder"):
        write_report(tmp_path / "nope")
    with pytest.raises(FileNotFoundError, match="nothing to report"):
        write_report(tmp_path)


def test_markdown_to_html_escapes_and_renders():
    page = markdown_to_html("# T <x>\n\n`code` **b**\n\n![cap](a.png)\n\n```\n<raw>\n```\n", "t")
    assert "<h1>T &lt;x&gt;</h1>" in page and "<code>code</code>" in page
    assert "<strong>b</strong>" in page
    assert '<img src="a.png"' in page and "&lt;raw&gt;" in page


def test_markdown_lists_become_html_lists():
    page = markdown_to_html("intro\n\n- `easy`: a 95% > b 75%\n- second <i>\n\nafter\n", "t")
    assert "<ul><li><code>easy</code>: a 95% &gt; b 75%</li><li>second &lt;i&gt;</li></ul>" in page
    assert "<p>after</p>" in page and "<p>- " not in page


def test_on_policy_round_is_labelled_with_the_papers_hard_numbers(tmp_path):
    run = tmp_path / "run"
    for set_dir in ("hard", "hard_round2"):
        d = run / "table2" / set_dir / "tactile_vision"
        d.mkdir(parents=True)
        agg = aggregate([Episode("mug", True, 0, 10.0, False)])
        (d / "metrics.json").write_text(json.dumps(agg))
    text = write_report(run)[0].read_text()
    assert "Grasping the `hard` objects (Table 2, models of the first round)" in text
    assert "(Table 2, models retrained with the on-policy data)" in text
    assert text.count("73.6%") == 2  # the paper's hard-set figure beside both rounds


def test_the_headline_says_win_lose_level_or_too_few():
    from regrasp.pipeline.headline import _verdict

    d = {"difference": 0.12, "low": 0.03, "high": 0.21, "placements": 220}
    assert _verdict("hard", d) == "**wins** on hard by 12.0 points [+3.0, +21.0]"
    d = {"difference": -0.395, "low": -0.481, "high": -0.31, "placements": 220}
    assert _verdict("hard", d) == "**loses** on hard by 39.5 points [-48.1, -31.0]"
    d = {"difference": -0.05, "low": -0.125, "high": 0.025, "placements": 220}
    assert _verdict("easy", d).startswith("is **level** on easy (-5.0 points")
    nan = float("nan")
    d = {"difference": -1.0, "low": nan, "high": nan, "placements": 1}
    assert _verdict("easy", d) == "cannot be compared on easy (1 paired placements)"


def test_the_headline_says_how_far_the_kept_student_is_from_the_cylinder_plus_10():
    from regrasp.evaluate.kept import KEPT_ROOT
    from regrasp.pipeline.headline import student_line

    path = KEPT_ROOT / "student" / "table2" / "student_minus_cylinder_hard.json"
    if not path.is_file():  # an installed package keeps no results
        assert student_line() == ""
        return
    d = json.loads(path.read_text())
    line = student_line()
    assert f"{d['success_a']:.1%} on hard against the cylinder's {d['success_b']:.1%}" in line
    short = 10.0 - 100 * d["difference"]
    assert (f"{short:.1f} points short" in line) == (short > 0)
