"""Where a result came from: the code's commit, the command, the date and the CPU, saved in
every output's config.json so that a table made from it can say so (``regrasp results``)."""

from __future__ import annotations

import datetime
import platform
import shlex
import subprocess
import sys
from pathlib import Path

import regrasp


def commit() -> str:
    """The source tree's git commit (short; "+dirty" with uncommitted changes), or
    "unknown" outside a git checkout."""
    here = Path(__file__).resolve().parent

    def git(*args: str) -> str:
        done = subprocess.run(
            ["git", "-C", str(here), *args], capture_output=True, text=True, timeout=10, check=True
        )
        return done.stdout.strip()

    try:
        sha = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no", "--", str(here))
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return sha + ("+dirty" if dirty else "")


def cpu() -> str:
    """The CPU's model name (Linux: /proc/cpuinfo), else what the platform says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


_COMMAND: list[str] = []  # the command line `regrasp` ran (set by cli.main), else sys.argv


def set_command(argv: list[str]) -> None:
    """Record the command line that is running (``regrasp SUBCOMMAND ...``)."""
    _COMMAND[:] = [str(a) for a in argv]


def provenance() -> dict[str, str]:
    """commit, command, date (UTC), CPU and the package's version."""
    return {
        "commit": commit(),
        "command": shlex.join(_COMMAND or sys.argv),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": cpu(),
        "version": regrasp.__version__,
    }
