"""Results kept in the repository: the README's and the docs' tables are their files' figures,
a changed figure is caught, and keeping copies the figures only, never over a folder."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from regrasp.cli.main import main
from regrasp.evaluate.kept import BLOCK, keep, render, update_markdown

ROOT = Path(__file__).resolve().parents[2]
KEPT = ROOT / "docs" / "results"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_every_table_of_the_readme_and_the_docs_is_what_its_folder_gives():
    blocks = {page.name: [m["folder"] for m in BLOCK.finditer(page.read_text())] for page in PAGES}
    assert len(blocks["README.md"]) >= 2  # the world and the recipe at least
    for page in PAGES:
        text, changed = update_markdown(page.read_text(), page.parent)
        assert changed == [], f"{page.name}: run `regrasp results --update {page.name}`"
        assert text == page.read_text()
    named = {Path(f).name for folders in blocks.values() for f in folders}
    assert named == {p.name for p in KEPT.iterdir() if p.is_dir()}  # none kept for nothing


def test_a_figure_changed_in_its_file_is_caught(tmp_path, capsys):
    folder = tmp_path / "results" / "worlds"
    shutil.copytree(KEPT / "cylinder_worlds", folder)
    page = tmp_path / "page.md"
    page.write_text("before\n<!-- results results/worlds -->\nold\n<!-- /results -->\nafter\n")
    assert main(["results", "--update", str(page), "--check"]) == 1
    assert main(["results", "--update", str(page)]) == 0
    assert main(["results", "--update", str(page), "--check"]) == 0
    text = page.read_text()
    assert text.startswith("before\n") and text.endswith("<!-- /results -->\nafter\n")
    path = folder / "realistic_minus_ideal_hard.json"
    d = json.loads(path.read_text())
    rate = f"{d['success_a']:.1%}"
    assert f"| hard | {rate} |" in text
    d["success_a"] = 0.5
    path.write_text(json.dumps(d))
    capsys.readouterr()
    assert main(["results", "--update", str(page), "--check"]) == 1
    assert "results/worlds" in capsys.readouterr().out
    assert main(["results", "--update", str(page)]) == 0
    assert "| hard | 50.0% |" in page.read_text()


def test_a_recipe_block_reads_every_column_from_its_files(tmp_path):
    folder = tmp_path / "recipe"
    shutil.copytree(KEPT / "recipe_demo", folder)
    before = render(folder)
    metrics = folder / "table2" / "vision" / "hard" / "metrics.json"
    m = json.loads(metrics.read_text())
    m["overall"]["set_average"] = 0.123
    metrics.write_text(json.dumps(m))
    after = render(folder)
    row = next(line for line in after.splitlines() if line.startswith("| hard |"))
    assert "12.3%" in row and before != after
    m1 = folder / "models" / "vision" / "metrics.json"
    v = json.loads(m1.read_text())
    v["val_auc"] = 0.5
    m1.write_text(json.dumps(v))
    assert re.search(r"\| vision \(\+ action\) \| [\d.]+% \([\d.]+%\) \| 0\.500 \|", render(folder))


def test_keep_copies_the_figures_only_and_never_over_a_folder(tmp_path, capsys):
    run = tmp_path / "run"
    (run / "table2" / "cylinder" / "easy").mkdir(parents=True)
    (run / "oracle" / "parts").mkdir(parents=True)
    (run / "data_r0").mkdir()
    ev = run / "table2" / "cylinder" / "easy"
    (ev / "metrics.json").write_text("{}")
    (ev / "config.json").write_text("{}")
    (ev / "episodes.jsonl").write_text("{}\n")
    (run / "oracle" / "parts" / "easy_0.json").write_text("{}")
    (run / "data_r0" / "collection.json").write_text("{}")
    (run / "recipe_minus_cylinder_easy.json").write_text("{}")
    (run / "checkpoint.pt").write_bytes(b"x")
    dest = tmp_path / "kept"
    files = keep(run, dest)
    assert sorted(str(p.relative_to(dest)) for p in files) == [
        "recipe_minus_cylinder_easy.json",
        "table2/cylinder/easy/config.json",
        "table2/cylinder/easy/metrics.json",
    ]
    (dest / "note").write_text("mine")
    assert main(["results", "--keep", str(run), "--into", str(dest)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (dest / "note").read_text() == "mine"
    assert (
        main(["results", "--keep", str(tmp_path / "nowhere"), "--into", str(tmp_path / "x")]) == 2
    )
    assert main(["results"]) == 2 and not (tmp_path / "x").exists()
    with pytest.raises(Exception, match="neither a recipe"):
        render(run / "table2")
