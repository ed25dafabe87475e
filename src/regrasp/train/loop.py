"""Training f(s, a): cross-entropy on the outcome, the paper's schedule, exact resume, DDP.

Splits: with ``folds``/``fold`` the test fold's objects are held out (the paper's K-fold by
object) and evaluated; otherwise 10% of the trials are. From the training trials another ~10%
is held out to fit Platt scaling. Splitting is by trial, so a trial's augmented examples never
straddle two splits. The batch order and the random crops are functions of (draw seed,
iteration; ``TrainConfig.draw_seed``), so a resumed run continues exactly as the
uninterrupted one would have.

Distributed: run under ``torchrun --nproc_per_node N``; every rank trains on its own share of
each step's examples, DistributedDataParallel averages the gradients (gloo on CPU, nccl on
GPU), rank 0 writes the outputs and checks at the end that all ranks hold the same weights.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as nnf

from regrasp import fields as F
from regrasp import fileio
from regrasp.data.dataset import GraspDataset, dataset_roots
from regrasp.data.splits import member_subsets, save_splits, split_rows
from regrasp.errors import ConfigError
from regrasp.model.checkpoint import CHECKPOINT_FILE
from regrasp.model.config import NO_ACTION_VARIANTS
from regrasp.train.augment import HUE_SEED_OFFSET, rotate_hue
from regrasp.train.batching import (
    CachedExamples,
    IterationBatches,
    example_mib,
    loader,
    maybe_cached,
    predict_logits,
)
from regrasp.train.config import TRAIN_PRESETS, TrainConfig
from regrasp.train.metrics import (
    accuracy,
    expected_calibration_error,
    fit_platt,
    platt_scaled,
    reliability_diagram,
    roc_auc,
    sigmoid,
)
from regrasp.train.ranking import (
    GroupedExamples,
    StateBatches,
    check_groups,
    state_groups,
    within_state_auc,
    within_state_rank_loss,
)
from regrasp.train.setup import Run, build_run, weights_in_sync
from regrasp.train.student import TeacherTargets, student_dataset
from regrasp.train.teacher import check_privileged


def train(
    data: str | Path | list[str | Path],
    out: str | Path,
    variant: str,
    preset: str,
    cfg: TrainConfig | None = None,
    folds: int | None = None,
    fold: int | None = None,
    pretrained: str | None = None,
    resume: bool = False,
    progress: bool = True,
    stop_after: int | None = None,
) -> dict[str, Any]:
    """Train one model; write checkpoint.pt, splits.json, metrics.json, log.csv,
    reliability.png.

    ``stop_after`` ends this run early at that iteration with a checkpoint (a time slice of
    a longer job); ``resume`` continues it exactly. Metrics are written when it completes."""
    roots, out = dataset_roots(data), Path(out)
    cfg = cfg or TRAIN_PRESETS.get(preset, TrainConfig())
    network = cfg.network(preset, variant)  # before any data
    if cfg.iterations < 1:
        raise ConfigError("iterations", f"must be at least 1, got {cfg.iterations}")
    if cfg.threads < 0:
        raise ConfigError("threads", f"must be at least 1 (0: automatic), got {cfg.threads}")
    if cfg.teacher:
        check_privileged(roots)
    everything = student_dataset(roots, cfg.kinds, cfg.label, cfg.teacher)
    if network.use_action and not everything.has_actions():
        raise ConfigError(
            "variant",
            f"{variant} conditions on an action and a pose, which "
            f"the grasps in {', '.join(map(str, roots))} lack (imported real "
            f"grasps); train a no-action variant: {', '.join(NO_ACTION_VARIANTS)}",
        )
    masks = split_rows(everything, cfg.seed, cfg.calib_fraction, cfg.val_fraction, folds, fold)
    masks, parts = member_subsets(
        everything, masks, cfg.seed, cfg.bootstrap if cfg.resampled else -1
    )
    if cfg.rank_weight > 0:  # before anything is written
        check_groups(state_groups(parts["train"]), cfg.rank_group, cfg.batch_size)
    if (out / CHECKPOINT_FILE).exists() and not resume:
        raise ConfigError(
            "resume", f"is needed to continue {out / CHECKPOINT_FILE} (or train into a new folder)"
        )
    threads_before = torch.get_num_threads()
    try:  # the run's thread count (set by build_run), this process's own again afterwards
        run = build_run(roots, out, variant, preset, cfg, parts, pretrained, resume)
        if cfg.teacher and run.world > 1:
            raise ConfigError("teacher", "trains a student in one process (no DDP)")
        run.teacher = TeacherTargets(cfg, roots, run.sim_config) if cfg.teacher else None
        return _run(run, everything, masks, roots, folds, fold, stop_after, progress)
    finally:
        torch.set_num_threads(threads_before)


def _run(
    run: Run,
    everything: GraspDataset,
    masks: dict,
    roots: list[Path],
    folds: int | None,
    fold: int | None,
    stop_after: int | None,
    progress: bool,
) -> dict[str, Any]:
    """Write the run's config and splits, train, calibrate and write the metrics."""
    cfg, out, variant, preset = run.cfg, run.out, run.variant, run.preset
    if run.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        config = {
            "variant": variant,
            "preset": preset,
            "data": [str(d) for d in roots],
            "folds": folds,
            "fold": fold,
            "train": asdict(cfg),
            "model": run.model.cfg.to_dict(),
            "world_size": run.world,
        }
        fileio.write_text(out / "config.json", json.dumps(config, indent=2))
        save_splits(out, everything, masks)
    end = cfg.iterations if stop_after is None else min(cfg.iterations, int(stop_after))
    t0 = time.perf_counter()
    seen = _iterate(run, end, progress)
    wall = time.perf_counter() - t0
    metrics: dict[str, Any] = {}
    if end < cfg.iterations:
        return metrics
    in_sync = weights_in_sync(run.net, run.world) if run.world > 1 else True
    if run.rank == 0:
        metrics = _finish(run)
        n = {f"n_{name}": len(ds) for name, ds in run.splits.items()}
        metrics.update(
            examples_per_s=seen * run.world / max(wall, 1e-9),
            wall_s=wall,
            world_size=run.world,
            ddp_ranks_in_sync=in_sync,
            variant=variant,
            preset=preset,
            folds=folds,
            fold=fold,
            **n,
        )
        fileio.write_text(out / "metrics.json", json.dumps(metrics, indent=2))
    if run.world > 1:
        dist.barrier()
    return metrics


def _iterate(run: Run, end: int, progress: bool) -> int:
    """Iterations [run.start, end); returns the examples this rank trained on."""
    from tqdm import tqdm

    cfg, out, rank = run.cfg, run.out, run.rank
    sampler, groups = _sampler(run, end)
    log_path = out / "log.csv"
    new_log = rank == 0 and (run.start == 0 or not log_path.exists())
    if rank == 0 and not new_log:
        _truncate_log(log_path, run.start)
    log = open(log_path, "w" if new_log else "a", newline="") if rank == 0 else None
    writer = csv.writer(log) if log else None
    if new_log:
        writer.writerow(["iteration", "loss", "lr", "val_accuracy"])
    seen = 0
    bar = tqdm(total=len(sampler), disable=not progress or rank != 0, desc="train", unit="it")
    run.net.train()
    try:
        data, workers, progress_set = _cached(run)
        if groups is not None:
            data = GroupedExamples(data, groups)
        for it, batch in zip(
            range(run.start, end), loader(data, sampler, workers=workers), strict=True
        ):
            loss = _step(run, batch, it)
            seen += len(batch[F.LABEL])
            done = it + 1
            bar.update(1)
            bar.set_postfix(loss=f"{loss:.3f}")
            if rank != 0:
                continue
            val_acc = ""
            if done % cfg.eval_every == 0 or done == cfg.iterations:
                # a progress figure, in the training's precision (metrics.json: float32)
                logits, labels = predict_logits(run.model, progress_set, precision=cfg.precision)
                val_acc = f"{accuracy(sigmoid(logits), labels):.4f}"
            writer.writerow([done, f"{loss:.5f}", f"{run.sched.get_last_lr()[0]:.3g}", val_acc])
            if done % cfg.checkpoint_every == 0 or done in (end, cfg.iterations):
                log.flush()
                run.save(done)
    finally:
        bar.close()
        if log:
            log.close()
    return seen


def _sampler(run: Run, end: int) -> tuple[torch.utils.data.Sampler, np.ndarray | None]:
    """The paper's batches, or with the ranking term state-grouped ones and each training
    example's state group."""
    cfg, n = run.cfg, len(run.splits["train"])
    seed = cfg.draw_seed
    if cfg.rank_weight == 0:
        batches = IterationBatches(n, cfg.batch_size, seed, run.start, end, run.rank, run.world)
        return batches, None
    groups = state_groups(run.splits["train"])  # checked by train() before anything was written
    batches = StateBatches(
        groups, cfg.batch_size, cfg.rank_group, seed, run.start, end, run.rank, run.world
    )
    return batches, groups


def _cached(run: Run) -> tuple[torch.utils.data.Dataset, int, torch.utils.data.Dataset]:
    """(training examples, DataLoader workers, progress examples): the training examples
    decoded once and kept in memory when they fit in ``cache_mib``, and the validation
    examples the log's progress figure reads (``progress_sample``), kept in what is left."""
    cfg = run.cfg
    data, workers = maybe_cached(run.splits["train"], cfg.cache_mib, cfg.num_workers)
    left = cfg.cache_mib - (example_mib(data) if isinstance(data, CachedExamples) else 0)
    progress = progress_sample(run.splits["val"], cfg.progress_val_examples, cfg.seed)
    return data, workers, maybe_cached(progress, left, 0)[0]


def progress_sample(val: GraspDataset, most: int, seed: int) -> GraspDataset:
    """At most ``most`` of the validation examples (all when ``most`` is 0 or not fewer than
    the split), drawn once from ``seed`` and kept in the split's order."""
    if most <= 0 or len(val) <= most:
        return val
    rows = np.random.default_rng([seed, len(val)]).choice(len(val), most, replace=False)
    return val.subset(np.sort(rows))


def _truncate_log(path: Path, last_iteration: int) -> None:
    """Keep the log's rows up to the checkpoint a run resumes from: a run stopped between
    checkpoints logged iterations that the resumed run computes again."""
    lines = path.read_text().splitlines(keepends=True)
    kept = lines[:1] + [
        line
        for line in lines[1:]
        if (it := line.split(",", 1)[0]).isdigit() and int(it) <= last_iteration
    ]
    fileio.write_text(path, "".join(kept))


def _step(run: Run, batch: dict, it: int) -> float:
    """One optimisation step on a batch; the random crops are seeded by (draw seed, iteration),
    the hue turns (``hue_augment``) by their own generator, so they leave the crops as
    they were."""
    cfg = run.cfg
    seed = cfg.draw_seed * 1_000_003 + it
    gen = torch.Generator().manual_seed(seed)
    if cfg.hue_augment:
        hue_gen = torch.Generator().manual_seed(seed + HUE_SEED_OFFSET)
        batch = {**batch, F.RGB: rotate_hue(batch[F.RGB], hue_gen)}
    dense = (
        None
        if run.teacher is None
        else (lambda net, state: run.teacher.loss(net, state, batch, it))
    )
    loss = train_step(
        run.net, run.opt, batch, gen, cfg.precision, run.device, cfg.rank_weight, dense
    )
    run.sched.step()
    return loss


def train_step(
    net: torch.nn.Module,
    opt: torch.optim.Optimizer,
    batch: dict,
    generator: torch.Generator,
    precision: str,
    device: torch.device,
    rank_weight: float = 0.0,
    dense=None,
) -> float:
    """Forward, cross-entropy (plus ``rank_weight`` x the within-state ranking term over the
    batch's ``F.STATE_GROUP``), backward, update; returns the loss. ``precision`` ``bf16``
    runs the passes under bfloat16 autocast; the logits and the loss are float32. ``dense(net,
    state)``, a student's (``train.student.TeacherTargets``), adds its teacher's term from the
    batch's encoded states (one process: a student does not run under DDP)."""
    batch = {k: (v.to(device) if torch.is_tensor(v) else v) for k, v in batch.items()}
    with torch.autocast(device.type, dtype=torch.bfloat16, enabled=precision == "bf16"):
        if dense is None:
            logits = net(batch, generator)
        else:
            state = net.encode_state(batch, generator)
            logits = net.score(state, batch.get(F.ACTION_VECTOR))
            extra = dense(net, state)
    labels = batch[F.LABEL].float()
    loss = nnf.binary_cross_entropy_with_logits(logits.float(), labels)
    if dense is not None:
        loss = loss + extra.float()
    if rank_weight > 0:
        groups = batch[F.STATE_GROUP]
        loss = loss + rank_weight * within_state_rank_loss(logits.float(), labels, groups)
    opt.zero_grad(set_to_none=True)
    loss.backward()
    opt.step()
    return loss.item()


def _finish(run: Run) -> dict[str, Any]:
    """Platt scaling on the calibration split, metrics on validation, final checkpoint."""
    model = run.model
    calib_logits, calib_labels = predict_logits(model, run.splits["calib"])
    a, b = fit_platt(calib_logits, calib_labels)
    model.platt.copy_(torch.tensor([a, b]))
    logits, labels = predict_logits(model, run.splits["val"])
    raw, calibrated = sigmoid(logits), platt_scaled(logits, (a, b))
    reliability_diagram(labels, raw, calibrated, run.out / "reliability.png")
    majority = max(labels.mean(), 1 - labels.mean())
    ranked, pairs = within_state_auc(logits, labels, state_groups(run.splits["val"]))
    run.save(run.cfg.iterations, extra={"platt": [a, b]})
    return {
        "val_accuracy": accuracy(raw, labels),
        "val_accuracy_calibrated": accuracy(calibrated, labels),
        "val_auc": roc_auc(logits, labels),
        "ece_before": expected_calibration_error(raw, labels),
        "ece_after": expected_calibration_error(calibrated, labels),
        "chance": float(majority),
        # the branches of one held-out state ordered right (NaN: no branched states)
        "val_within_state_auc": ranked,
        "val_within_state_pairs": pairs,
        "platt": [a, b],
        "iterations": run.cfg.iterations,
    }
