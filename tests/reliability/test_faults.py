"""Faults a user meets: another command's folder as --out, a full disk, Ctrl-C, a closed pipe.
Each ends in one line naming the cause, with exit status 2 (input), 3 (environment) or 130
(interrupted), and leaves what was finished intact."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from tests.conftest import TEST_OBJECTS

from regrasp import fileio
from regrasp.cli.main import (
    EXIT_ENVIRONMENT,
    EXIT_INPUT,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    main,
)
from regrasp.data.shards import list_shards, read_index
from regrasp.errors import RegraspError

COLLECT = ["collect", "--objects", str(TEST_OBJECTS), "--no-progress", "--shard-trials", "1"]


def test_claimed_folders_refuse_other_commands(tmp_path):
    run = fileio.claim_folder(tmp_path / "run", "training")
    assert (run / fileio.KIND_FILE).read_text() == "training\n"
    assert fileio.claim_folder(run, "training") == run  # its own kind: resumed
    with pytest.raises(RegraspError, match="holds a training run, not a evaluation one"):
        fileio.claim_folder(run, "evaluation")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    with pytest.raises(RegraspError, match="not empty and was not made by regrasp"):
        fileio.claim_folder(tmp_path / "mine", "collection")
    fileio.claim_folder(tmp_path / "mine", "collection", force=True)
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep me"
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "collection.json").write_text("{}")  # made before the markers
    fileio.claim_folder(tmp_path / "old", "collection")
    with pytest.raises(RegraspError, match="a file, not a folder"):
        fileio.claim_folder(tmp_path / "mine" / "notes.txt", "collection")


def test_evaluate_into_a_training_folder_is_refused_and_changes_nothing(tmp_path, capsys):
    run = fileio.claim_folder(tmp_path / "model", "training")
    (run / "config.json").write_text('{"variant": "tactile_vision"}')
    before = {p.name: p.read_bytes() for p in run.iterdir()}
    args = [
        "evaluate",
        "--objects",
        str(TEST_OBJECTS),
        "--policy",
        "cylinder",
        "--trials",
        "1",
        "--out",
        str(run),
        "--no-progress",
    ]
    assert main(args) == EXIT_INPUT
    assert "holds a training run, not a evaluation one" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before
    assert (
        main(
            [
                "evaluate",
                "--objects",
                str(TEST_OBJECTS),
                "--policy",
                "cylinder",
                "--out",
                str(run / "config.json"),
            ]
        )
        == EXIT_INPUT
    )
    assert "a file, not a folder" in capsys.readouterr().err


def _tiny_tmpfs(root: Path, size: str) -> Path | None:
    """A tmpfs of ``size`` mounted at a fresh folder, or None where mounting is not allowed."""
    target = root / f"tmpfs-{uuid.uuid4().hex[:6]}"
    target.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(target)], capture_output=True
    )
    return target if done.returncode == 0 else None


@pytest.mark.parametrize("disk", ["tmpfs", "patched"])
def test_collect_on_a_full_disk_ends_in_one_line_and_keeps_the_finished_shards(
    disk, tmp_path, capsys, monkeypatch
):
    mount = _tiny_tmpfs(tmp_path, "1m") if disk == "tmpfs" else None
    if disk == "tmpfs" and mount is None:
        pytest.skip("mounting a tmpfs is not allowed here; the patched writer stands in")
    try:
        if mount is None:  # the shard writer's disk fills after two shards
            real_open, calls = open, []

            def full_after_two(path, mode="r", *a, **k):
                if "w" in mode and str(path).endswith(".h5.tmp"):
                    calls.append(path)
                    if len(calls) > 2:
                        raise OSError(errno.ENOSPC, "No space left on device", str(path))
                return real_open(path, mode, *a, **k)

            import regrasp.data.shards as shards

            monkeypatch.setattr(shards, "open", full_after_two, raising=False)
            out = tmp_path / "ds"
        else:
            out = mount / "ds"
        assert main([*COLLECT, "--trials", "12", "--workers", "1", "--out", str(out)]) == (
            EXIT_ENVIRONMENT
        )
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "no space left on device" in err[0]
        assert "finished shards are kept; the same command resumes" in err[0]
        shards_kept = list_shards(out)
        assert 0 < len(shards_kept) < 12
        assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))
        for shard in shards_kept:
            read_index(shard)  # each one whole
    finally:
        if mount is not None:
            subprocess.run(["umount", str(mount)], check=False)


def test_train_on_a_full_disk_says_so(small_dataset, tmp_path, capsys, monkeypatch):
    def full(self, data):
        raise OSError(errno.ENOSPC, "No space left on device", str(self))

    monkeypatch.setattr(Path, "write_bytes", full)  # the checkpoint's writer
    args = [
        "train",
        str(small_dataset),
        "--preset",
        "tiny",
        "--iterations",
        "2",
        "--out",
        str(tmp_path / "m"),
        "--no-progress",
    ]
    assert main(args) == EXIT_ENVIRONMENT
    err = capsys.readouterr().err
    assert "no space left on device" in err and "checkpoint.pt" in err
    assert "continue with --resume" in err
    assert not [p for p in (tmp_path / "m").iterdir() if p.name.endswith(".tmp")]


def test_ctrl_c_is_one_line_and_exit_130(small_dataset, tmp_path, capsys, monkeypatch):
    import regrasp.train.loop as loop

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(loop, "train_step", interrupted)
    args = [
        "train",
        str(small_dataset),
        "--preset",
        "tiny",
        "--out",
        str(tmp_path / "m"),
        "--no-progress",
    ]
    assert main(args) == EXIT_INTERRUPTED
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "regrasp train: interrupted; the last checkpoint is kept; continue with --resume"
    ]


def _collection_with_workers_running(out: Path) -> subprocess.Popen:
    """`regrasp collect --workers 2` into ``out`` in a session of its own, returned once two
    shards are written (its workers are running) or it ended."""
    cmd = [
        sys.executable,
        "-m",
        "regrasp.cli.main",
        *COLLECT,
        "--trials",
        "40",
        "--workers",
        "2",
        "--out",
        str(out),
    ]

    # A test run started in the background (`make test &`) inherits SIGINT ignored, and so
    # would the command: give it the default, as a terminal's Ctrl-C finds it.
    def default_sigint() -> None:
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    proc = subprocess.Popen(
        cmd, stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=default_sigint
    )
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if out.is_dir() and len(list_shards(out)) >= 2:
            break
        time.sleep(0.2)
    return proc


def test_sigint_stops_a_collection_with_workers_cleanly(tmp_path):
    """A real Ctrl-C (SIGINT to the process group) of `regrasp collect --workers 2`: one line
    on stderr, status 130, no worker traceback, every finished shard readable."""
    out = tmp_path / "ds"
    proc = _collection_with_workers_running(out)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_INTERRUPTED, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines == [
        "regrasp collect: interrupted; finished shards are kept; the same command resumes"
    ], err
    for shard in list_shards(out):
        read_index(shard)


def _running_in_group(pgid: int) -> list[int]:
    """Processes of process group ``pgid`` that still run (zombies excluded: a container's
    init may never reap them), from /proc."""
    running = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue  # ended while we looked
        if int(fields[2]) == pgid and fields[0] not in "ZX":
            running.append(int(stat.parent.name))
    return running


def test_sigterm_to_a_collection_stops_its_workers_too(tmp_path):
    """`kill PID` (SIGTERM to the parent alone, as `timeout` or a scheduler's time limit
    sends it) of `regrasp collect --workers 2`: one line, status 143, and no worker process
    left running (Python's default for SIGTERM ends the parent and orphans its workers)."""
    out = tmp_path / "ds"
    proc = _collection_with_workers_running(out)
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_TERMINATED, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines == [
        "regrasp collect: terminated; finished shards are kept; the same command resumes"
    ], err
    deadline = time.time() + 20
    while (alive := _running_in_group(proc.pid)) and time.time() < deadline:
        time.sleep(0.2)
    for pid in alive:
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"worker processes {alive} outlived the collection"
    for shard in list_shards(out):
        read_index(shard)


def test_a_closed_pipe_is_not_a_traceback(small_dataset, monkeypatch):
    """`regrasp dataset info DIR | head -1`: the reader went away; no traceback."""

    class ClosedPipe:
        def write(self, text):
            raise BrokenPipeError(errno.EPIPE, "Broken pipe")

        def flush(self):
            pass

        def fileno(self):
            raise OSError(errno.EBADF, "not a real file")

    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    assert main(["dataset", "info", str(small_dataset)]) == EXIT_INPUT


def test_out_under_a_file_or_without_permission_is_one_line(tmp_path, capsys, monkeypatch):
    (tmp_path / "file").write_text("x")
    args = ["evaluate", "--objects", str(TEST_OBJECTS), "--policy", "cylinder", "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "file" / "sub")]) == EXIT_ENVIRONMENT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "a path component is a file, not a folder" in err[0]
    read_only = _tiny_tmpfs(tmp_path, "1m")
    if read_only is not None:  # a read-only file system (root ignores permission bits)
        try:
            subprocess.run(["mount", "-o", "remount,ro", str(read_only)], check=True)
            assert main([*args, "--out", str(read_only / "run")]) == EXIT_ENVIRONMENT
            assert "read-only file system" in capsys.readouterr().err
        finally:
            subprocess.run(["umount", str(read_only)], check=False)

    def denied(self, *a, **k):
        raise PermissionError(errno.EACCES, "Permission denied", str(self))

    monkeypatch.setattr(Path, "mkdir", denied)
    assert main([*args, "--out", str(tmp_path / "denied")]) == EXIT_ENVIRONMENT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "permission denied" in err[0] and "denied" in err[0]


def test_a_demo_folder_from_before_the_markers_is_resumed(tmp_path):
    old = tmp_path / "demo"
    (old / "data").mkdir(parents=True)
    (old / "data" / "collection.json").write_text("{}")
    fileio.claim_folder(old, "demo")
    assert (old / fileio.KIND_FILE).read_text() == "demo\n"
    with pytest.raises(RegraspError, match="holds a demo run"):
        fileio.claim_folder(old, "evaluation")


SWALLOWING_COMMAND = """
import os, signal, sys, time
from regrasp.cli import main as m

class SendsAndSwallows:  # a SIGTERM handled inside __del__: Python only prints it
    def __del__(self):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(100000):
                pass
        except m.Terminated:
            print("raised in __del__", file=sys.stderr)
            raise

def run(args):
    SendsAndSwallows()
    deadline = time.time() + 5
    while time.time() < deadline:
        time.sleep(0.01)
    print("went on", file=sys.stderr)
    return 0

def subcommands(parser):
    return next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")

build = m.build_parser
def with_the_command():
    parser = build()
    objects = subcommands(parser).choices["objects"]
    subcommands(objects).choices["list"].set_defaults(run=run, kept="nothing to keep")
    return parser

m.build_parser = with_the_command
sys.exit(m.main(["objects", "list", "train"]))
"""


def test_a_sigterm_swallowed_in_a_finaliser_still_stops_the_command():
    """A SIGTERM handled inside a __del__ or a garbage-collection callback (JAX's, in an
    evaluation) raised where Python only prints "Exception ignored": the command then ran on.
    It is sent again, and the command stops with status 143."""
    proc = subprocess.run(
        [sys.executable, "-c", SWALLOWING_COMMAND], capture_output=True, text=True, timeout=60
    )
    assert proc.stderr.splitlines() == [
        "raised in __del__",  # and swallowed there
        "regrasp objects: terminated; nothing to keep",
    ], proc.stderr
    assert proc.returncode == EXIT_TERMINATED
