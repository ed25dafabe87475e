"""Jobs through one stateful worker per process (each holds a World): in this process, or in
spawned local processes. Used by the data collection and the oracle."""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

_WORKER: Callable | None = None


def _init(make: Callable, args: tuple) -> None:
    global _WORKER
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    _WORKER = make(*args)


def _run(job: Any) -> Any:
    assert _WORKER is not None
    return _WORKER(job)


def map_unordered(make: Callable, args: tuple, jobs: Iterable, workers: int) -> Iterator:
    """``make(*args)`` builds a callable worker (picklable ``make`` and ``args``); each job's
    result, in completion order. One worker in this process when ``workers <= 1``, else
    ``workers`` spawned processes (EGL and JAX do not survive a fork), each with its own."""
    jobs = list(jobs)
    if not jobs:
        return
    if workers <= 1:
        worker = make(*args)
        yield from map(worker, jobs)
        return
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        min(workers, len(jobs)), mp_context=ctx, initializer=_init, initargs=(make, args)
    )
    try:
        for future in as_completed([pool.submit(_run, job) for job in jobs]):
            yield future.result()
    except BaseException:  # Ctrl-C, a failed job, a consumer that stopped: stop the workers
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:  # a job cut short leaves at most a .tmp file behind
            process.terminate()
        raise
    pool.shutdown()
