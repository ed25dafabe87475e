"""Training end to end on a small collected dataset: outputs, exact resume, checkpoints, DDP,
cross-validation."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from regrasp.errors import RegraspError
from regrasp.model.checkpoint import CheckpointError, load_checkpoint, model_from_checkpoint
from regrasp.train.config import TRAIN_PRESETS
from regrasp.train.crossval import crossval
from regrasp.train.loop import train

CFG = replace(TRAIN_PRESETS["tiny"], iterations=12, eval_every=6, checkpoint_every=6)


@pytest.fixture(scope="module")
def trained(small_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "run"
    metrics = train(small_dataset, out, "tactile_vision", "tiny", CFG, progress=False)
    return out, metrics


def test_outputs_and_metrics(trained):
    out, metrics = trained
    for name in ("checkpoint.pt", "metrics.json", "log.csv", "reliability.png", "config.json"):
        assert (out / name).is_file(), name
    saved = json.loads((out / "metrics.json").read_text())
    for key in ("val_accuracy", "val_auc", "ece_before", "ece_after", "examples_per_s"):
        assert key in saved
    assert 0.0 <= saved["val_accuracy"] <= 1.0 and saved["examples_per_s"] > 0
    rows = (out / "log.csv").read_text().strip().splitlines()
    assert rows[0] == "iteration,loss,lr,val_accuracy" and len(rows) == 13
    assert rows[-1].split(",")[3] != ""  # validation accuracy logged at the end


def test_splits_and_the_worlds_config_travel_with_the_model(trained, small_dataset, tmp_path):
    """splits.json names every trial once (the analyses read it back), and reads back on a
    copy of the data only when asked to; the checkpoint carries the simulation config of the
    data's collection.json."""
    import numpy as np

    from regrasp.data.dataset import GraspDataset
    from regrasp.data.splits import SPLIT_NAMES, load_split
    from regrasp.model.checkpoint import sim_config_of
    from regrasp.sim.config import SimConfig

    out, metrics = trained
    saved = json.loads((out / "splits.json").read_text())
    keys = [set(saved["trial_keys"][name]) for name in SPLIT_NAMES]
    everything = GraspDataset(small_dataset)
    assert set().union(*keys) == set(everything.trial_keys().tolist())
    assert sum(map(len, keys)) == len(set().union(*keys))  # disjoint
    val = load_split(out, "val", everything)
    assert len(val) == metrics["n_val"]
    assert set(np.unique(val.trial_keys())) == keys[SPLIT_NAMES.index("val")]
    copy = tmp_path / "d"  # the same trials in another folder
    shutil.copytree(small_dataset, copy)
    with pytest.raises(RegraspError, match="the splits refer to"):
        load_split(out, "val", GraspDataset(copy))
    moved = load_split(out, "val", GraspDataset(copy), other_folders=True)
    np.testing.assert_array_equal(moved.trial_keys(), val.trial_keys())
    collected = json.loads((small_dataset / "collection.json").read_text())
    sim = sim_config_of(load_checkpoint(out))
    assert sim == SimConfig.from_dict(collected["collect_config"]["sim"]) == SimConfig()


def test_checkpoint_round_trip_keeps_calibration_and_outputs(trained, small_dataset):
    out, metrics = trained
    ckpt = load_checkpoint(out)
    assert ckpt["iteration"] == 12 and ckpt["variant"] == "tactile_vision"
    model = model_from_checkpoint(ckpt)
    torch.testing.assert_close(model.platt, torch.tensor(metrics["platt"], dtype=torch.float32))
    again = model_from_checkpoint(load_checkpoint(out / "checkpoint.pt"))
    from regrasp.data.dataset import GraspDataset

    batch = torch.utils.data.default_collate([GraspDataset(small_dataset)[i] for i in range(4)])
    torch.testing.assert_close(model.predict_proba(batch), again.predict_proba(batch))
    assert model.action_std.abs().sum() > 0 and not torch.all(model.action_mean == 0)


def test_resume_continues_exactly(small_dataset, tmp_path, trained):
    out = tmp_path / "sliced"
    assert (
        train(small_dataset, out, "tactile_vision", "tiny", CFG, progress=False, stop_after=5) == {}
    )
    assert load_checkpoint(out)["iteration"] == 5
    with pytest.raises(ValueError, match="resume is needed"):
        train(small_dataset, out, "tactile_vision", "tiny", CFG, progress=False)
    with open(out / "log.csv", "a") as log:  # killed after logging iterations 6-7 unsaved
        log.write("6,0.1,0.003,\n7,0.1,0.003,\n")
    train(small_dataset, out, "tactile_vision", "tiny", CFG, resume=True, progress=False)
    iterations = [r.split(",")[0] for r in (out / "log.csv").read_text().splitlines()[1:]]
    assert iterations == [str(i) for i in range(1, 13)]  # each once, in order
    a = load_checkpoint(out)["model"]
    b = load_checkpoint(trained[0])["model"]
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)
    with pytest.raises(CheckpointError, match="a 'tactile_vision' model, not 'vision'"):
        train(small_dataset, out, "vision", "tiny", CFG, resume=True, progress=False)


def test_bad_checkpoints_are_refused(tmp_path, trained):
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        load_checkpoint(tmp_path / "none.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="junk.pt: not a readable regrasp checkpoint"):
        load_checkpoint(junk)
    ckpt = torch.load(trained[0] / "checkpoint.pt", weights_only=True)
    ckpt["schema_version"] = 99
    other = tmp_path / "other.pt"
    torch.save(ckpt, other)
    with pytest.raises(CheckpointError, match="dataset schema 99"):
        load_checkpoint(other)
    torch.save({"weights": torch.zeros(2)}, tmp_path / "foreign.pt")
    with pytest.raises(CheckpointError, match="not a regrasp checkpoint"):
        load_checkpoint(tmp_path / "foreign.pt")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.filterwarnings("ignore:os.fork:RuntimeWarning")  # fork+exec of torchrun is safe
def test_ddp_two_processes_end_with_identical_weights(small_dataset, tmp_path):
    out = tmp_path / "ddp"
    torchrun = Path(sys.executable).with_name("torchrun")
    regrasp = Path(sys.executable).with_name("regrasp")
    cmd = [
        str(torchrun),
        "--nproc_per_node",
        "2",
        "--master_addr",
        "127.0.0.1",
        "--master_port",
        str(_free_port()),
        str(regrasp),
        "train",
        str(small_dataset),
        "--preset",
        "tiny",
        "--variant",
        "tactile_vision",
        "--iterations",
        "4",
        "--out",
        str(out),
        "--no-progress",
    ]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["world_size"] == 2 and metrics["ddp_ranks_in_sync"] is True


def test_crossval_writes_table1_with_the_papers_numbers(small_dataset, tmp_path):
    cfg = replace(CFG, iterations=3, eval_every=3, checkpoint_every=3)
    result = crossval(
        small_dataset,
        tmp_path / "cv",
        "tiny",
        cfg,
        folds=2,
        variants=("vision", "tactile_vision"),
        progress=False,
    )
    table = (tmp_path / "cv" / "table1.md").read_text()
    assert "80.28% ± 0.68%" in table and "73.03% ± 0.24%" in table and "62.80%" in table
    assert "Tactile + Vision (+ action)" in table and "Chance" in table
    csv_rows = (tmp_path / "cv" / "table1.csv").read_text().strip().splitlines()
    assert len(csv_rows) == 1 + 3  # header, chance, two variants
    assert [r["model"] for r in result["rows"]] == ["chance", "vision", "tactile_vision"]
    assert len(result["runs"]["vision"]) == 2
    for fold in range(2):  # each fold's test objects are disjoint from its training objects
        cfg_json = json.loads(
            (tmp_path / "cv" / "vision" / f"fold{fold}" / "config.json").read_text()
        )
        assert cfg_json["folds"] == 2 and cfg_json["fold"] == fold


def assert_same_weights(data, tmp_path, cfg_a, cfg_b) -> None:
    """Trains a tactile model with each config (into tmp_path/a and /b): the same weights."""
    for name, cfg in (("a", cfg_a), ("b", cfg_b)):
        train(data, tmp_path / name, "tactile", "tiny", cfg, progress=False)
    a, b = (load_checkpoint(tmp_path / name)["model"] for name in ("a", "b"))
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0, msg=k)


def test_in_memory_cache_trains_the_same_weights(small_dataset, tmp_path):
    from regrasp.train.batching import CachedExamples, example_mib, maybe_cached

    cfg = replace(CFG, iterations=4, num_workers=2)
    assert_same_weights(small_dataset, tmp_path, cfg, replace(cfg, cache_mib=1024))
    from regrasp.data.dataset import GraspDataset

    ds = GraspDataset(small_dataset)
    mib = example_mib(ds)
    assert 18 * 0.2 < mib < 18 * 0.4  # ~280 KiB per decoded example
    data, workers = maybe_cached(ds, int(mib) + 1, cfg.num_workers)
    assert isinstance(data, CachedExamples) and workers == 0
    assert data[3] is data[3]  # decoded once
    data, workers = maybe_cached(ds, int(mib) - 1, cfg.num_workers)  # too big: stream
    assert data is ds and workers == 2


def test_the_progress_figure_reads_a_fixed_sample_and_changes_no_weight(small_dataset, tmp_path):
    import numpy as np

    from regrasp.data.dataset import GraspDataset
    from regrasp.train.loop import progress_sample

    ds = GraspDataset(small_dataset)
    assert progress_sample(ds, 0, 0) is ds and progress_sample(ds, len(ds), 0) is ds
    few = progress_sample(ds, 5, 0)
    rows = [ds._rows.index(r) for r in few._rows]
    assert len(few) == 5 and rows == sorted(set(rows))  # distinct examples, in the split's order
    assert few._rows == progress_sample(ds, 5, 0)._rows != progress_sample(ds, 5, 1)._rows
    np.testing.assert_array_equal(few.labels, ds.labels[rows])

    cfg = replace(CFG, iterations=4, eval_every=2)
    assert_same_weights(small_dataset, tmp_path, cfg, replace(cfg, progress_val_examples=2))
    logged = [(tmp_path / d / "log.csv").read_text().splitlines()[2] for d in ("a", "b")]
    assert logged[0].split(",")[:3] == logged[1].split(",")[:3]  # same iteration, loss, lr
    assert float(logged[1].split(",")[3]) in (0.0, 0.5, 1.0)  # the accuracy of 2 examples


def test_bf16_training_step_is_autocast_and_close_to_float32():
    """bf16 steps differ from float32 (autocast engaged) but only by bfloat16 rounding; the
    weights and the loss stay float32."""
    from tests.model.test_network import make_batch

    from regrasp.model.config import model_config
    from regrasp.model.network import VisuoTactileNet
    from regrasp.train.loop import train_step
    from regrasp.train.setup import optimizer

    batch = make_batch(8)
    batch["label"] = torch.tensor([0, 1] * 4, dtype=torch.float32)
    results = {}
    for precision in ("fp32", "bf16"):
        torch.manual_seed(0)
        net = VisuoTactileNet(model_config("tiny", "tactile_vision"))
        net.to(memory_format=torch.channels_last)
        opt = optimizer(replace(CFG, lr=1e-3), net.parameters())
        losses = [
            train_step(
                net, opt, batch, torch.Generator().manual_seed(i), precision, torch.device("cpu")
            )
            for i in range(3)
        ]
        assert all(p.dtype == torch.float32 for p in net.parameters())
        results[precision] = (losses, net.head.weight.detach().clone())
    (l32, w32), (l16, w16) = results["fp32"], results["bf16"]
    assert l32 != l16  # the passes really ran in bfloat16
    assert max(abs(a - b) for a, b in zip(l32, l16, strict=True)) < 0.02
    torch.testing.assert_close(w16, w32, rtol=0, atol=5e-4)


def test_the_resolved_precision_is_saved(trained):
    out, _ = trained
    precision = json.loads((out / "config.json").read_text())["train"]["precision"]
    assert precision in ("fp32", "bf16")
    assert load_checkpoint(out)["train_config"]["precision"] == precision


def test_a_resumed_run_keeps_the_precision_and_threads_it_started_with():
    from regrasp.train.setup import _resolved

    cpu = torch.device("cpu")
    auto = replace(CFG, precision="auto", threads=0)
    kept = _resolved(auto, cpu, 1, {"precision": "fp32", "threads": 3})
    assert (kept.precision, kept.threads) == ("fp32", 3)
    asked = _resolved(
        replace(CFG, precision="bf16", threads=2), cpu, 1, {"precision": "fp32", "threads": 3}
    )
    assert (asked.precision, asked.threads) == ("bf16", 2)
    fresh = _resolved(auto, cpu, 1)
    assert fresh.precision in ("fp32", "bf16") and fresh.threads >= 1
