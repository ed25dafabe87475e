"""What the README and the docs promise that a machine can check: the test count, the length,
the links, no ticket numbers or history words, and that the Python example runs."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
# Words that date a figure by the history of the work instead of by date and commit, and
# references to a tracker outside the repository.
HISTORY = re.compile(
    r"\bissue\b|\bissue's\b|\bticket\b|\bsession\b|\bthis round\b|\blast round\b|\btoday\b|"
    r"\btwo worlds ago\b|#\d{2,}\b",
    re.IGNORECASE,
)


def test_the_readme_is_short():
    assert len(README.read_text().splitlines()) <= 210


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda p: p.name)
def test_no_ticket_numbers_or_history_words(path):
    found = [
        f"{path.name}:{i}: {m.group(0)!r}"
        for i, line in enumerate(path.read_text().splitlines(), 1)
        for m in HISTORY.finditer(line)
    ]
    assert found == []


def test_the_readmes_links_exist():
    links = re.findall(r"\]\(([^)#]+)\)", README.read_text())
    assert links and [link for link in links if not (ROOT / link).exists()] == []


def test_the_readme_states_the_number_of_tests_pytest_collects():
    stated = re.search(r"`make test`\s+runs\s+([\d,]+)\s+tests", README.read_text())
    assert stated, "the README says how many tests `make test` runs"
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    ).stdout
    collected = re.search(r"(\d+) tests? collected", out)
    assert collected, out[-500:]
    assert int(stated.group(1).replace(",", "")) == int(collected.group(1))


def test_the_python_example_runs(tiny_model):
    """The README's Python example, with the tests' tiny model and one regrasp at most."""
    text = README.read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    assert 'build_policy("runs/demo/models/tactile_vision", recipe("recommended"))' in code
    code = code.replace('"runs/demo/models/tactile_vision"', repr(str(tiny_model)))
    code = code.replace('recipe("recommended")', 'recipe("recommended", max_regrasps=1)')
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr[-2000:]
    success, regrasps, force = out.stdout.split()
    assert success in ("True", "False") and int(regrasps) <= 1 and 4.0 <= float(force) <= 25.0
