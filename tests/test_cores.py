"""Cores this process may use and how many other processes keep busy (training's threads)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

from regrasp import cores


def test_stat_ticks_count_only_the_allowed_cpus(tmp_path, monkeypatch):
    stat = tmp_path / "stat"
    stat.write_text("cpu  10 0 10 80 0 0 0 0 0 0\n"
                    "cpu0 1 0 1 8 0 0 0 0 0 0\n"
                    "cpu1 5 0 5 30 10 0 0 0 0 0\n"
                    "cpu2 100 0 0 0 0 0 0 0 0 0\n"
                    "intr 123\n")  # fmt: skip
    monkeypatch.setattr(cores, "PROC_STAT", stat)
    assert cores._busy_and_total_ticks({0, 1}) == (12, 60)  # idle and iowait are not busy
    assert cores._busy_and_total_ticks({2}) == (100, 100)
    monkeypatch.setattr(cores, "PROC_STAT", tmp_path / "missing")
    assert cores._busy_and_total_ticks({0}) is None and cores.busy_elsewhere(0.01) == 0.0


def test_a_cgroup_quota_caps_the_allowed_cores(tmp_path, monkeypatch):
    quota = tmp_path / "cpu.max"
    monkeypatch.setattr(cores, "CGROUP_CPU_MAX", quota)
    quota.write_text("max 100000\n")
    affinity = cores.allowed_cores()
    assert affinity >= 1
    quota.write_text("50000 100000\n")  # half a core: one thread
    assert cores.allowed_cores() == 1
    assert cores.threads_for(3) == 3  # asked for: as asked


def _spin_until(stop: float) -> None:
    while time.time() < stop:
        pass


def test_another_busy_process_is_seen_and_this_ones_own_work_is_not():
    """Measured against what the machine's other processes already keep busy (a test run
    beside other work sees that load too)."""
    baseline = cores.busy_elsewhere(0.8)
    spin = "import time\nt = time.time()\nwhile time.time() - t < 3: pass\n"
    other = subprocess.Popen([sys.executable, "-c", spin])
    try:
        time.sleep(0.3)
        assert cores.busy_elsewhere(0.8) > baseline + 0.6
    finally:
        other.kill()
        other.wait()
    worker = threading.Thread(target=_spin_until, args=(time.time() + 1.2,))
    worker.start()
    try:  # this process's own thread is not "elsewhere"
        assert cores.busy_elsewhere(0.8) < baseline + 0.4
    finally:
        worker.join()
