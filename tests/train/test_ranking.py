"""The within-state ranking term: its loss and AUC by hand, state-grouped batches (every
example once an epoch, a state's branches together, resumable, split across DDP ranks), and
training with it (refused without branches, resumed exactly, the paper's path unchanged), and
its column in the cross-validation table."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from regrasp.data.dataset import GraspDataset
from regrasp.errors import ConfigError
from regrasp.model.checkpoint import load_checkpoint
from regrasp.train.config import TRAIN_PRESETS, TrainConfig
from regrasp.train.crossval import crossval
from regrasp.train.loop import train
from regrasp.train.ranking import (
    StateBatches,
    state_groups,
    within_state_auc,
    within_state_rank_loss,
)

CFG = replace(TRAIN_PRESETS["tiny"], iterations=6, eval_every=3, checkpoint_every=3)
RANKED = replace(CFG, rank_weight=1.0, rank_group=2)


def test_the_pairwise_loss_by_hand():
    groups = torch.tensor([0, 0, 1, 1, 2])
    labels = torch.tensor([1.0, 0.0, 1.0, 1.0, 0.0])  # one pair: (0 held, 1 dropped)
    right = within_state_rank_loss(torch.tensor([2.0, 1.0, 0.0, 5.0, 9.0]), labels, groups)
    wrong = within_state_rank_loss(torch.tensor([1.0, 2.0, 0.0, 5.0, 9.0]), labels, groups)
    assert right.item() == pytest.approx(math.log1p(math.exp(-1.0)))
    assert wrong.item() == pytest.approx(math.log1p(math.exp(1.0)))
    z = torch.tensor([1.0, 2.0, 0.0, 5.0, 9.0], requires_grad=True)
    within_state_rank_loss(z, labels, groups).backward()
    assert z.grad[0] < 0 < z.grad[1]  # descent raises the held branch, lowers the dropped one
    assert not z.grad[2:].any()  # no pair across states or among equal outcomes
    z = torch.zeros(3, requires_grad=True)
    none = within_state_rank_loss(z, torch.tensor([1.0, 1.0, 0.0]), torch.tensor([0, 0, 1]))
    none.backward()
    assert none.item() == 0.0 and not z.grad.any()


def test_within_state_auc_by_hand():
    logits = np.array([3.0, 1.0, 2.0, 0.0, 0.0, 5.0, 7.0])
    labels = np.array([1, 0, 0, 1, 0, 1, 0])
    groups = np.array([0, 0, 0, 1, 1, 2, 3])
    auc, pairs = within_state_auc(logits, labels, groups)
    assert pairs == 3  # (0,1), (0,2), (3,4); states 2 and 3 have one outcome each
    assert auc == pytest.approx((1 + 1 + 0.5) / 3)
    assert math.isnan(within_state_auc(logits, labels, np.arange(7))[0])


def test_state_groups_join_a_states_branches_and_nothing_else(branched_dataset):
    ds = GraspDataset(branched_dataset)
    groups = state_groups(ds)
    keys, kinds = ds.trial_keys(), ds.row_kinds
    for g in np.unique(groups):
        rows = np.nonzero(groups == g)[0]
        assert len({keys[r] for r in rows}) == 1 and len({kinds[r] for r in rows}) == 1
        assert len(rows) == (4 if kinds[rows[0]] in ("grasp", "release") else 1)
    assert len(np.unique(groups)) == 4 * (2 + 4)  # per trial: grasp, release, 4 holds


def test_state_batches_keep_states_together_every_example_once():
    groups = np.repeat(np.arange(6), 4)  # six states of four branches
    groups = np.concatenate([groups, 100 + np.arange(8)])  # eight examples on their own
    n_units = 6 + 2
    per_epoch = n_units // 2  # batch 8 = 2 units of 4
    batches = list(StateBatches(groups, 8, 4, seed=3, start=0, end=2 * per_epoch))
    first_epoch = np.concatenate(batches[:per_epoch])
    assert sorted(first_epoch) == list(range(len(groups)))
    for batch in batches:
        for unit in (batch[:4], batch[4:]):
            g = groups[unit]
            assert len(set(g)) == 1 or (g >= 100).all()
    tail = list(StateBatches(groups, 8, 4, seed=3, start=3, end=2 * per_epoch))
    assert tail == batches[3:]  # a resumed run draws the same batches
    ranks = [list(StateBatches(groups, 8, 4, 3, 0, 2, rank=r, world=2)) for r in range(2)]
    assert [ranks[0][0], ranks[1][0], ranks[0][1], ranks[1][1]] == batches[:4]
    other = list(StateBatches(groups, 8, 4, seed=4, start=0, end=per_epoch))
    assert other != batches[:per_epoch]


def test_the_ranking_term_needs_branches(small_dataset, tmp_path):
    out = tmp_path / "m"
    with pytest.raises(ConfigError, match="several labelled regrasps"):
        train(small_dataset, out, "tactile_vision", "tiny", RANKED, progress=False)
    assert not out.exists()  # refused before anything was written
    with pytest.raises(ConfigError, match="divide the batch size"):
        train(
            small_dataset,
            out,
            "tactile_vision",
            "tiny",
            replace(RANKED, rank_group=3),
            progress=False,
        )
    with pytest.raises(ConfigError, match="rank_weight"):
        TrainConfig(rank_weight=-1.0)


def test_training_with_the_ranking_term_resumes_exactly(branched_dataset, tmp_path):
    whole = train(
        branched_dataset, tmp_path / "a", "tactile_vision", "tiny", RANKED, progress=False
    )
    assert whole["val_within_state_pairs"] >= 0
    part = train(
        branched_dataset,
        tmp_path / "b",
        "tactile_vision",
        "tiny",
        RANKED,
        progress=False,
        stop_after=3,
    )
    assert part == {}
    train(
        branched_dataset,
        tmp_path / "b",
        "tactile_vision",
        "tiny",
        RANKED,
        resume=True,
        progress=False,
    )
    with pytest.raises(ConfigError, match="rank_weight"):
        other = replace(RANKED, rank_weight=0.5)
        train(branched_dataset, tmp_path / "b", "tactile_vision", "tiny", other, resume=True)
    paper = train(branched_dataset, tmp_path / "c", "tactile_vision", "tiny", CFG, progress=False)
    a, b, c = (load_checkpoint(tmp_path / n)["model"] for n in "abc")
    for key in a:
        assert torch.equal(a[key], b[key]), key
    assert any(not torch.equal(a[k], c[k]) for k in a)  # the term and its batches changed it
    saved = load_checkpoint(tmp_path / "a")["train_config"]
    assert saved["rank_weight"] == 1.0 and saved["rank_group"] == 2
    assert math.isnan(paper["val_within_state_auc"]) or paper["val_within_state_pairs"] > 0


def _finished_folds(out, variant, within):
    """Fold runs already finished (crossval reads their metrics.json back, trains nothing)."""
    for fold, w in enumerate(within):
        metrics = {"chance": 0.6, "val_accuracy": 0.7 + fold / 100, "val_auc": 0.8}
        metrics |= {"ece_after": 0.05} | ({} if w is None else {"val_within_state_auc": w})
        (out / variant / f"fold{fold}").mkdir(parents=True)
        (out / variant / f"fold{fold}" / "metrics.json").write_text(json.dumps(metrics))


def test_crossval_reports_the_within_state_auc_on_branched_data(branched_dataset, tmp_path):
    out = tmp_path / "cv"
    _finished_folds(out, "tactile_vision", [0.7, float("nan"), 0.8])  # a fold without pairs
    result = crossval(branched_dataset, out, "tiny", CFG, folds=3, variants=("tactile_vision",))
    row = result["rows"][1]
    assert row["model"] == "tactile_vision"
    assert row["within_state_auc"] == pytest.approx(0.75)  # the folds that have pairs
    assert math.isnan(result["rows"][0]["within_state_auc"])  # chance has none
    table = (out / "table1.md").read_text()
    assert "| within-state AUC |" in table and "| 0.750 |" in table
    header, chance, line = (out / "table1.csv").read_text().splitlines()
    assert header.split(",")[5] == "within_state_auc" and chance.split(",")[5] == "nan"
    assert line.split(",")[5] == "0.7500"


def test_crossval_without_branches_keeps_table_1s_columns(small_dataset, tmp_path):
    out = tmp_path / "cv"
    _finished_folds(out, "vision", [None, None])
    result = crossval(small_dataset, out, "tiny", CFG, folds=2, variants=("vision",))
    assert math.isnan(result["rows"][1]["within_state_auc"])
    table = (out / "table1.md").read_text()
    assert "within-state" not in table and table.count("|---") == 5
