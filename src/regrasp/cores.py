"""How many cores this process may use, and how many of them other processes keep busy.

PyTorch starts one intra-op thread per core it sees. Beside another busy process (a
collection on the same two cores) those threads wait on each other at every parallel region
whenever one of them is descheduled: measured here, cpu-preset training fell from about 350 to
40 examples/s beside a 1-worker collection, and ran at 215 with one thread. So training picks
its thread count from the cores that are free when it starts (``threads_for``) and keeps it
for the whole run: the weights depend on the thread count, and a resumed run must compute as
the uninterrupted one did.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

PROC_STAT = Path("/proc/stat")
CGROUP_CPU_MAX = Path("/sys/fs/cgroup/cpu.max")


def allowed_cores() -> int:
    """Cores this process may run on: its CPU affinity, capped by a cgroup CPU quota (a
    container's ``--cpus``). ``os.cpu_count()`` counts the host's cores instead."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cores = cores or 1
    try:
        quota, period = CGROUP_CPU_MAX.read_text().split()[:2]
        if quota != "max":
            cores = min(cores, max(1, math.ceil(int(quota) / int(period))))
    except (OSError, ValueError):
        pass
    return cores


def _busy_and_total_ticks(cpus: set[int]) -> tuple[int, int] | None:
    """Summed (busy, total) clock ticks of ``cpus`` from /proc/stat; None where unreadable."""
    try:
        lines = PROC_STAT.read_text().splitlines()
    except OSError:
        return None
    busy = total = 0
    for line in lines:
        name, *values = line.split()
        if not (name.startswith("cpu") and name[3:].isdigit() and int(name[3:]) in cpus):
            continue
        ticks = [int(v) for v in values[:8]]  # user nice system idle iowait irq softirq steal
        total += sum(ticks)
        busy += sum(ticks) - ticks[3] - ticks[4]
    return (busy, total) if total else None


def busy_elsewhere(window_s: float = 0.5) -> float:
    """Cores kept busy by other processes over the next ``window_s``, of the allowed ones
    (this process's own use subtracted); 0 where /proc/stat cannot be read."""
    cpus = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else set()
    before, own_before, t0 = _busy_and_total_ticks(cpus), _own_cpu_s(), time.perf_counter()
    time.sleep(window_s)
    after, own_after, t1 = _busy_and_total_ticks(cpus), _own_cpu_s(), time.perf_counter()
    if before is None or after is None or after[1] <= before[1]:
        return 0.0
    busy_cores = (after[0] - before[0]) / (after[1] - before[1]) * len(cpus)
    return max(0.0, busy_cores - (own_after - own_before) / (t1 - t0))


def _own_cpu_s() -> float:
    t = os.times()
    return t.user + t.system


def threads_for(requested: int = 0) -> int:
    """``requested`` if positive, else the allowed cores that no other process keeps busy
    (at least one)."""
    if requested > 0:
        return requested
    cores = allowed_cores()
    return max(1, min(cores, round(cores - busy_elsewhere())))
