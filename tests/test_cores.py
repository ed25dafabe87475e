"""Cores this process may use and how many other processes keep busy (training's threads)."""

from __future__ import annotations

from regrasp import cores


def test_stat_ticks_count_only_the_allowed_cpus(tmp_path, monkeypatch):
    stat = tmp_path / "stat"
    stat.write_text(
        "cpu  10 0 10 80 0 0 0 0 0 0\n"
        "cpu0 1 0 1 8 0 0 0 0 0 0\n"
        "cpu1 5 0 5 30 10 0 0 0 0 0\n"
        "cpu2 100 0 0 0 0 0 0 0 0 0\n"
        "intr 123\n"
    )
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


def test_another_busy_process_is_seen_and_this_ones_own_work_is_not(monkeypatch):
    """Over a window, two allowed cores: 150 of 200 ticks busy is 1.5 busy cores; this
    process used 0.5 s of CPU in that 1 s, so 1.0 core is busy elsewhere. Readings are
    scripted, so the machine's own load cannot change the answer."""
    monkeypatch.setattr(cores.os, "sched_getaffinity", lambda pid: {0, 1})
    ticks = iter([(1000, 4000), (1150, 4200)])
    own = iter([10.0, 10.5])
    clock = iter([100.0, 101.0])
    monkeypatch.setattr(cores, "_busy_and_total_ticks", lambda cpus: next(ticks))
    monkeypatch.setattr(cores, "_own_cpu_s", lambda: next(own))
    monkeypatch.setattr(cores.time, "perf_counter", lambda: next(clock))
    monkeypatch.setattr(cores.time, "sleep", lambda s: None)
    assert cores.busy_elsewhere(1.0) == 1.0
    ticks, own, clock = iter([(0, 100), (200, 300)]), iter([0.0, 2.0]), iter([0.0, 1.0])
    assert cores.busy_elsewhere(1.0) == 0.0  # all of it this process's own: never negative


def test_threads_are_the_cores_left_free(monkeypatch):
    monkeypatch.setattr(cores, "allowed_cores", lambda: 2)
    for busy, threads in ((0.0, 2), (0.7, 1), (1.0, 1), (2.0, 1), (0.3, 2)):
        monkeypatch.setattr(cores, "busy_elsewhere", lambda window_s=0.5, b=busy: b)
        assert cores.threads_for() == threads, busy
