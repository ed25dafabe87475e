"""Ensembles: bootstrap of the training objects, out-of-bag calibration, one checkpoint
scored together (the planner's use of the members: tests/plan/test_ensemble_planning.py)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from fos_layout import write_fos_folder
from regrasp.cli.main import main
from regrasp.collect.fos import import_fos, scan_sources
from regrasp.data.dataset import GraspDataset
from regrasp.data.splits import bootstrap_member, split_rows
from regrasp.errors import ConfigError
from regrasp.model.checkpoint import CheckpointError, load_checkpoint, model_from_checkpoint
from regrasp.model.ensemble import Ensemble
from regrasp.plan.scoring import FastScorer
from regrasp.train.config import TRAIN_PRESETS
from regrasp.train.ensemble import train_ensemble


@pytest.fixture(scope="module")
def many_objects(tmp_path_factory):
    """Ten objects, three imported grasps each (tiny images): a dataset for the splits."""
    root = tmp_path_factory.mktemp("objects")
    names = [f"thing{i}" for i in range(10)]
    write_fos_folder(
        root / "src", names, per_object=3, files=1, kinect_hw=(27, 48), gelsight_hw=(24, 32)
    )
    cfg = scan_sources(root / "src", (16, 16), (12, 16))
    import_fos(root / "src", root / "d", cfg, progress=False)
    return GraspDataset(root / "d")


def test_bootstrap_members_train_on_drawn_objects_and_calibrate_on_the_rest(many_objects):
    ds = many_objects
    masks = split_rows(ds, 0, 0.1, 0.1, folds=5, fold=0)
    train_objects = set(ds.object_names[masks["train"]])
    draws = []
    for member in range(4):
        rows, m = bootstrap_member(ds, masks, 0, member)
        drawn = ds.object_names[rows]
        assert set(drawn) <= train_objects and np.all(masks["train"][rows])
        per_object = {
            o: int((masks["train"] & (ds.object_names == o)).sum()) for o in train_objects
        }
        counts = {o: int((drawn == o).sum()) // per_object[o] for o in set(drawn)}
        assert all((drawn == o).sum() % per_object[o] == 0 for o in set(drawn))  # whole objects
        assert sum(counts.values()) == len(train_objects)  # as many draws as objects
        out_of_bag = train_objects - set(drawn)
        assert set(ds.object_names[m["calib"]]) >= out_of_bag and not out_of_bag & set(drawn)
        assert np.array_equal(m["val"], masks["val"])  # the same held-out objects for all
        draws.append(tuple(sorted(counts.items())))
        again, _ = bootstrap_member(ds, masks, 0, member)
        assert np.array_equal(rows, again)
    assert len(set(draws)) > 1


@pytest.fixture(scope="module")
def ensemble_dir(small_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("ensemble") / "e"
    cfg = replace(TRAIN_PRESETS["tiny"], iterations=3)
    train_ensemble(small_dataset, out, "tactile_vision", "tiny", cfg, 2, progress=False)
    return out


def test_an_ensemble_checkpoint_scores_all_members_at_once(ensemble_dir, small_dataset):
    ensemble = model_from_checkpoint(load_checkpoint(ensemble_dir))
    assert isinstance(ensemble, Ensemble) and len(ensemble) == 2
    a, b = (model_from_checkpoint(load_checkpoint(ensemble_dir / f"member{i}")) for i in (0, 1))
    item = GraspDataset(small_dataset)[0]
    vectors = np.random.default_rng(0).normal(size=(50, 13)).astype(np.float32)
    members = FastScorer(ensemble).member_probabilities(item, vectors)
    assert members.shape == (2, 50)
    np.testing.assert_allclose(members[0], FastScorer(a).probabilities(item, vectors), atol=1e-6)
    np.testing.assert_allclose(members[1], FastScorer(b).probabilities(item, vectors), atol=1e-6)
    differ = [not torch.equal(x, y) for x, y in zip(a.parameters(), b.parameters(), strict=True)]
    assert all(differ)  # each its own initialisation and data
    np.testing.assert_allclose(
        FastScorer(ensemble).probabilities(item, vectors), members.mean(0), atol=1e-6
    )
    assert FastScorer(a).member_probabilities(item, vectors).shape == (1, 50)
    metrics = json.loads((ensemble_dir / "metrics.json").read_text())
    assert metrics["members"] == 2 and 0 <= metrics["ece_after"] <= 1
    assert (ensemble_dir / "reliability.png").is_file()


def test_a_finished_ensemble_is_not_retrained(ensemble_dir, small_dataset):
    before = [(ensemble_dir / f"member{i}" / "checkpoint.pt").stat().st_mtime_ns for i in (0, 1)]
    cfg = replace(TRAIN_PRESETS["tiny"], iterations=3)
    train_ensemble(small_dataset, ensemble_dir, "tactile_vision", "tiny", cfg, 2, progress=False)
    after = [(ensemble_dir / f"member{i}" / "checkpoint.pt").stat().st_mtime_ns for i in (0, 1)]
    assert before == after


def test_single_model_uses_refuse_an_ensemble(ensemble_dir, tmp_path, capsys):
    from regrasp.model.checkpoint import single_model

    with pytest.raises(CheckpointError, match="an ensemble; the analyses takes one model"):
        single_model(load_checkpoint(ensemble_dir), "the analyses")
    assert main(["train", "x", "--ensemble", "1", "--out", str(tmp_path / "o")]) == 2
    assert "--ensemble must be a whole number in [2, 64]" in capsys.readouterr().err


def test_an_all_objects_ensemble_keeps_the_single_model_as_member_0(small_dataset, tmp_path):
    """``ensemble_sample="all"``: member 0 is the single model weight for weight (so a
    trained model is reused as member 0), the other members start elsewhere and train on the
    same rows."""
    from regrasp.train.loop import train

    cfg = replace(TRAIN_PRESETS["tiny"], iterations=3)
    train(small_dataset, tmp_path / "single", "tactile_vision", "tiny", cfg, progress=False)
    out = tmp_path / "e"
    all_cfg = replace(cfg, ensemble_sample="all")
    train_ensemble(small_dataset, out, "tactile_vision", "tiny", all_cfg, 2, progress=False)
    single, m0, m1 = (
        model_from_checkpoint(load_checkpoint(d)) for d in (tmp_path / "single", *_members(out))
    )
    for x, y in zip(single.state_dict().values(), m0.state_dict().values(), strict=True):
        assert torch.equal(x, y)
    assert not all(torch.equal(x, y) for x, y in zip(m0.parameters(), m1.parameters(), strict=True))
    rows = [json.loads((d / "splits.json").read_text()) for d in _members(out)]
    assert rows[0] == rows[1] == json.loads((tmp_path / "single" / "splits.json").read_text())
    saved = json.loads((out / "config.json").read_text())["train"]
    assert saved["ensemble_sample"] == "all"


def test_a_seeds_member_is_a_retraining_of_the_same_splits(small_dataset, tmp_path):
    """``ensemble_sample="seeds"``: a finished single model is member 0; member 1 has the
    single model's splits and the initialisation of an "all" member 1, but its own batch
    order and crops, so its weights are not the "all" member's."""
    from regrasp.train.loop import train

    cfg = replace(TRAIN_PRESETS["tiny"], iterations=3)
    train(small_dataset, tmp_path / "single", "tactile_vision", "tiny", cfg, progress=False)
    for sample in ("all", "seeds"):
        train_ensemble(
            small_dataset,
            tmp_path / sample,
            "tactile_vision",
            "tiny",
            replace(cfg, ensemble_sample=sample),
            2,
            progress=False,
            first_member=tmp_path / "single" if sample == "seeds" else None,
        )
    all1, seeds1 = (
        model_from_checkpoint(load_checkpoint(tmp_path / s / "member1")) for s in ("all", "seeds")
    )
    pairs = zip(all1.parameters(), seeds1.parameters(), strict=True)
    assert not all(torch.equal(x, y) for x, y in pairs)
    splits = [
        json.loads((tmp_path / s / "splits.json").read_text())["trial_keys"]
        for s in ("single", "all/member1", "seeds/member1")
    ]
    assert splits[0] == splits[1] == splits[2]
    assert replace(cfg, ensemble_sample="seeds", bootstrap=1).draw_seed != cfg.seed
    assert replace(cfg, ensemble_sample="all", bootstrap=1).draw_seed == cfg.seed


def test_a_trained_model_becomes_member_0_only_if_it_is_what_member_0_would_be(
    small_dataset, tmp_path
):
    from regrasp.train.loop import train

    cfg = replace(TRAIN_PRESETS["tiny"], iterations=3, ensemble_sample="all")
    single = tmp_path / "single"
    train(small_dataset, single, "tactile_vision", "tiny", TRAIN_PRESETS["tiny"], progress=False)
    for wrong, match in (
        (replace(cfg, ensemble_sample="bootstrap"), "needs --ensemble-sample all"),
        (cfg, "differs in iterations"),
    ):
        with pytest.raises(ConfigError, match=match):
            train_ensemble(
                small_dataset,
                tmp_path / "no",
                "tactile_vision",
                "tiny",
                wrong,
                2,
                progress=False,
                first_member=single,
            )
        assert not (tmp_path / "no").exists()  # nothing written
    out = tmp_path / "e"
    cfg = replace(cfg, iterations=TRAIN_PRESETS["tiny"].iterations)
    train_ensemble(
        small_dataset, out, "tactile_vision", "tiny", cfg, 2, progress=False, first_member=single
    )
    copied = out / "member0" / "checkpoint.pt"
    assert copied.read_bytes() == (single / "checkpoint.pt").read_bytes()
    assert len(model_from_checkpoint(load_checkpoint(out))) == 2


def _members(out):
    return [out / f"member{i}" for i in (0, 1)]


def test_ensemble_sample_is_checked(tmp_path, capsys):
    with pytest.raises(ConfigError, match="ensemble_sample must be one of bootstrap, all, seeds"):
        replace(TRAIN_PRESETS["tiny"], ensemble_sample="half")
    assert main(["train", "x", "--ensemble-sample", "all", "--out", str(tmp_path / "o")]) == 2
    assert "--ensemble-sample needs --ensemble K" in capsys.readouterr().err


def test_an_ensemble_reports_its_within_state_ranking(branched_dataset, ensemble_dir, tmp_path):
    """The mean prediction's within-state AUC, over the same held-out branch pairs as its
    members'; NaN on unbranched data."""
    cfg = replace(TRAIN_PRESETS["tiny"], iterations=3, ensemble_sample="seeds")
    m = train_ensemble(
        branched_dataset,
        tmp_path / "e",
        "tactile_vision",
        "tiny",
        cfg,
        2,
        folds=2,
        fold=1,
        progress=False,
    )
    pairs = [r["val_within_state_pairs"] for r in m["member_metrics"]]
    assert m["val_within_state_pairs"] == pairs[0] == pairs[1] > 0
    assert 0.0 <= m["val_within_state_auc"] <= 1.0
    assert np.isnan(json.loads((ensemble_dir / "metrics.json").read_text())["val_within_state_auc"])


def test_ensemble_metrics_read_the_validation_split_they_are_given(
    ensemble_dir, small_dataset, tmp_path
):
    """The default is member 0's split; another folder's splits.json is read instead (a
    combination of models trained apart, experiments/combine_models.py)."""
    from regrasp.train.ensemble import ensemble_metrics

    cfg = TRAIN_PRESETS["tiny"]
    default = ensemble_metrics(ensemble_dir, [small_dataset], cfg)
    splits = json.loads((ensemble_dir / "member0" / "splits.json").read_text())
    (tmp_path / "same").mkdir()
    (tmp_path / "same" / "splits.json").write_text(json.dumps(splits))
    same = ensemble_metrics(ensemble_dir, [small_dataset], cfg, splits_from=tmp_path / "same")
    assert (same["n_val"], same["ece_after"]) == (default["n_val"], default["ece_after"])
    keys = splits["trial_keys"]
    keys["val"], keys["train"] = keys["train"], keys["val"]
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "splits.json").write_text(json.dumps(splits))
    other = ensemble_metrics(ensemble_dir, [small_dataset], cfg, splits_from=tmp_path / "other")
    assert other["n_val"] == 3 * len(keys["val"]) > default["n_val"]
