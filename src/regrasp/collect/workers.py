"""Run trials into a dataset folder: in this process, in local worker processes, or as Ray
actors on a cluster. Resumable: finished shards are kept, missing trials are collected.

Trial ids 0..N-1 are split into chunks; each chunk becomes one shard, written by the worker
that ran it. The output folder must be shared by all workers (a cluster needs a shared file
system for ``--backend ray``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from regrasp import fields as F
from regrasp.collect.onpolicy import run_policy_branched_trial
from regrasp.collect.protocol import CollectConfig, run_branched_trial, run_trial
from regrasp.data.schema import schema_version
from regrasp.data.shards import prepare_dataset_folder, shard_name, write_shard
from regrasp.errors import ConfigError, check_count
from regrasp.parallel import map_unordered
from regrasp.sim.objects import ObjectSet

BACKENDS = ("local", "ray")
MAX_TRIALS = 10_000_000  # trials of one collection (about 40 core-days)
MAX_WORKERS = 1024
# Builds the on-policy collection's policy in each worker (picklable: a module-level function
# or a functools.partial of one); the policy's ``act(observation, rng)`` chooses the regrasp.
PolicyFactory = Callable[[], Any]


@dataclass
class ChunkSummary:
    trials: int = 0  # states: first grasps
    regrasps: int = 0  # labelled regrasps: one a trial, or its branches
    examples: int = 0
    successes: int = 0  # of the regrasps
    label_agree: int = 0  # regrasps whose tactile label matches the simulator's
    fallen: int = 0
    bytes: int = 0
    seconds: dict[str, float] = field(default_factory=dict)  # physics, camera, gelsight, ...

    def add(self, other: ChunkSummary) -> None:
        for name in (
            "trials",
            "regrasps",
            "examples",
            "successes",
            "label_agree",
            "fallen",
            "bytes",
        ):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        for key, value in other.seconds.items():
            self.seconds[key] = self.seconds.get(key, 0.0) + value


def _collection_meta(cfg: CollectConfig, objects: ObjectSet) -> dict:
    meta = {
        # branched trials store their states' privileged fields (collect.protocol._state)
        "schema_version": schema_version(cfg.branches > 1, privileged=True),
        "collect_config": cfg.to_dict(),
        "objects_source": objects.source,
        "objects_sha256": objects.content_sha256,
    }
    return json.loads(json.dumps(meta))  # tuples -> lists, as they read back


def prepare_output(out: Path, cfg: CollectConfig, objects: ObjectSet) -> set[int]:
    """Create or check the output folder (``data.shards.prepare_dataset_folder``); return
    finished trial ids. A folder collected with another configuration (seed, objects,
    ranges) is refused rather than mixed."""
    meta = _collection_meta(cfg, objects)
    return prepare_dataset_folder(out, meta, ("schema_version", "collect_config", "objects_sha256"))


def plan_chunks(done: set[int], n_trials: int, shard_trials: int) -> list[list[int]]:
    """Missing trial ids below n_trials, in runs of consecutive ids of at most shard_trials."""
    chunks: list[list[int]] = []
    for i in range(n_trials):
        if i in done:
            continue
        if chunks and chunks[-1][-1] == i - 1 and len(chunks[-1]) < shard_trials:
            chunks[-1].append(i)
        else:
            chunks.append([i])
    return chunks


class Collector:
    """Holds one World and turns chunks of trial ids into shards. One per worker."""

    def __init__(
        self,
        objects: ObjectSet,
        cfg: CollectConfig,
        out: str,
        policy_factory: PolicyFactory | None = None,
    ):
        import regrasp  # noqa: F401  (MUJOCO_GL before MuJoCo, in a fresh worker process)
        from regrasp.sim.world import World

        self.cfg, self.out = cfg, Path(out)
        self.world = World(objects, cfg.sim)
        self.policy = None if cfg.on_policy is None else policy_factory()
        self.attrs = {
            "collect_config": cfg.to_dict(),
            "objects_sha256": objects.content_sha256,
            "objects_source": objects.source,
        }

    def __call__(self, trial_ids: list[int]) -> ChunkSummary:
        return self.run(trial_ids)

    def run(self, trial_ids: list[int]) -> ChunkSummary:
        start = time.perf_counter()
        before = dict(self.world.timings_s)
        summary = ChunkSummary()
        examples = []
        for trial_id in trial_ids:
            if self.cfg.branches > 1 and self.policy is not None:
                results = run_policy_branched_trial(self.world, trial_id, self.cfg, self.policy)
            elif self.cfg.branches > 1:
                results = run_branched_trial(self.world, trial_id, self.cfg, self.cfg.branches)
            else:
                results = [run_trial(self.world, trial_id, self.cfg, self.policy)]
            summary.trials += 1
            for result in results:
                examples.extend(result.examples)
                summary.regrasps += 1
                summary.successes += int(result.success)
                summary.fallen += int(result.fallen)
                ex = result.examples[0]
                summary.label_agree += int(ex[F.LABEL_SIM] == ex[F.LABEL_TACTILE])
        t_write = time.perf_counter()
        path = self.out / shard_name(trial_ids[0], len(trial_ids))
        summary.bytes = write_shard(path, examples, {**self.attrs, "trial_ids": trial_ids})
        summary.examples = len(examples)
        end = time.perf_counter()
        summary.seconds = {k: self.world.timings_s[k] - before[k] for k in before}
        summary.seconds["writing"] = end - t_write
        summary.seconds["total"] = end - start
        return summary


def run_local(
    chunks: list[list[int]],
    objects: ObjectSet,
    cfg: CollectConfig,
    out: Path,
    workers: int,
    policy_factory: PolicyFactory | None = None,
) -> Iterator[ChunkSummary]:
    """Embedded (workers=1, no extra process) or a pool of spawned worker processes."""
    yield from map_unordered(Collector, (objects, cfg, str(out), policy_factory), chunks, workers)


def run_ray(
    chunks: list[list[int]],
    objects: ObjectSet,
    cfg: CollectConfig,
    out: Path,
    workers: int,
    address: str | None,
    policy_factory: PolicyFactory | None = None,
) -> Iterator[ChunkSummary]:
    """One Ray actor per worker, each with its own World; chunks are handed out as they free."""
    import ray
    from ray.util import ActorPool

    started = not ray.is_initialized()
    if started:
        kwargs = {"address": address} if address else {"num_cpus": workers}
        ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
    try:
        actor_cls = ray.remote(num_cpus=1)(Collector)
        actors = [
            actor_cls.remote(objects, cfg, str(out.resolve()), policy_factory)
            for _ in range(workers)
        ]
        pool = ActorPool(actors)
        yield from pool.map_unordered(lambda actor, chunk: actor.run.remote(chunk), chunks)
    finally:
        if started:
            ray.shutdown()


def check_collect(
    n_trials: int,
    cfg: CollectConfig,
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
    has_policy: bool = False,
) -> None:
    """``collect``'s arguments checked, before anything is written (ConfigError)."""
    check_count("trials", n_trials, 1, MAX_TRIALS)
    check_count("workers", workers, 1, MAX_WORKERS)
    if backend not in BACKENDS:
        raise ConfigError("backend", f"must be one of {BACKENDS}, got {backend!r}")
    if address and backend != "ray":
        raise ConfigError("address", "needs the ray backend")
    if (cfg.on_policy is not None) != has_policy:
        raise ConfigError("policy_factory", "is needed exactly when collecting on-policy")


def collect(
    objects: ObjectSet,
    n_trials: int,
    out: Path,
    cfg: CollectConfig,
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
    progress: bool = True,
    policy_factory: PolicyFactory | None = None,
) -> ChunkSummary:
    """Collect trials 0..n_trials-1 into ``out`` (resuming), return what this run added. An
    on-policy collection (``cfg.on_policy``) needs ``policy_factory``."""
    check_collect(n_trials, cfg, workers, backend, address, policy_factory is not None)
    done = prepare_output(out, cfg, objects)
    chunks = plan_chunks(done, n_trials, cfg.shard_trials)
    total = ChunkSummary()
    if not chunks:
        return total
    if backend == "ray":
        results: Iterable[ChunkSummary] = run_ray(
            chunks, objects, cfg, out, workers, address, policy_factory
        )
    else:
        results = run_local(chunks, objects, cfg, out, workers, policy_factory)
    from tqdm import tqdm

    todo = sum(map(len, chunks))
    with tqdm(total=todo, unit="trial", disable=not progress, desc="collect") as bar:
        for summary in results:
            total.add(summary)
            bar.update(summary.trials)
            bar.set_postfix(success=f"{total.successes / max(1, total.regrasps):.1%}")
    return total
