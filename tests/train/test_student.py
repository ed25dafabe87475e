"""A student: the paper's network with the teacher's scores of planner-drawn actions as
soft targets beside its labels."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from regrasp import fields as F
from regrasp.cli.main import main
from regrasp.data.dataset import GraspDataset
from regrasp.model.checkpoint import load_checkpoint
from regrasp.train.config import TRAIN_PRESETS
from regrasp.train.student import TeacherTargets


@pytest.fixture(scope="module")
def teacher(branched_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("student_teacher") / "t"
    assert main(["train", str(branched_dataset), "--variant", "privileged", "--out", str(out)]) == 0
    return out


def _batch(branched_dataset, rows=(0, 1, 2)):
    ds = GraspDataset(branched_dataset, privileged=True)
    items = [ds[i] for i in rows]
    return torch.utils.data.default_collate(items)


def test_the_drawn_actions_are_the_planners_and_the_targets_the_teachers(teacher, branched_dataset):
    from conftest import TEST_OBJECTS
    from regrasp.model.teacher import teacher_features
    from regrasp.sim.objects import load_object_set
    from regrasp.sim.privileged import object_properties

    cfg = replace(TRAIN_PRESETS["tiny"], teacher=str(teacher), teacher_actions=500)
    targets = TeacherTargets(cfg, [branched_dataset], None)
    batch = _batch(branched_dataset)
    vectors, probs = targets.targets(batch, it=3)
    again, probs_again = targets.targets(batch, it=3)
    assert torch.equal(vectors, again) and torch.equal(probs, probs_again)  # seeded by it
    assert not torch.equal(vectors, targets.targets(batch, it=4)[0])
    assert vectors.shape == (3 * 500, 13) and probs.shape == (1500,)
    low, high = targets.ranges.low, targets.ranges.high
    a = vectors[:, :5].numpy()
    assert (a[:, :4] >= low[:4] - 1e-6).all() and (a[:, :4] <= high[:4] + 1e-6).all()
    force_only = (np.abs(a[:, :4]).sum(axis=1) == 0).mean()
    assert 0.005 < force_only < 0.05  # the planner's 100 in 5,000
    # the first state's targets are the teacher's probability of those actions
    spec = load_object_set(TEST_OBJECTS).get(batch[F.OBJECT_NAME][0])
    x = teacher_features(
        batch[F.OBJECT_POSE][0].numpy(),
        batch[F.GRIPPER_POSE_TRUE][0].numpy(),
        object_properties(spec),
        a[:500],
        float(batch[F.FORCE_BEFORE][0]),
    )
    np.testing.assert_allclose(probs[:500].numpy(), targets.teacher.probability(x), rtol=1e-5)


def _train(data, out, *extra):
    args = ["train", str(data), "--out", str(out), "--preset", "tiny", "--iterations", "3"]
    assert main([*args, "--no-progress", *extra]) == 0
    return load_checkpoint(out)["model"]


def test_the_teacher_term_changes_the_weights_and_at_weight_zero_nothing(
    teacher, branched_dataset, tmp_path
):
    plain = _train(branched_dataset, tmp_path / "plain")
    zero = _train(
        branched_dataset, tmp_path / "zero", "--teacher", str(teacher), "--teacher-weight", "0"
    )
    taught = _train(branched_dataset, tmp_path / "taught", "--teacher", str(teacher))
    assert all(torch.equal(plain[k], zero[k]) for k in plain)  # the paper's loss, bit for bit
    assert any(not torch.equal(plain[k], taught[k]) for k in plain)
    cfg = load_checkpoint(tmp_path / "taught")["train_config"]
    assert cfg["teacher"] == str(teacher.resolve()) and cfg["teacher_actions"] == 32


def test_a_student_needs_privileged_data_and_a_teacher(teacher, small_dataset, tmp_path, capsys):
    out = tmp_path / "s"
    base = ["train", str(small_dataset), "--out", str(out), "--preset", "tiny"]
    assert main([*base, "--teacher", str(teacher)]) == 2
    err = capsys.readouterr().err.strip()
    assert "schema 5" in err and "\n" not in err
    assert main([*base, "--teacher-actions", "8"]) == 2
    assert "--teacher-actions needs --teacher" in capsys.readouterr().err
    assert main([*base, "--teacher", str(small_dataset)]) == 2  # not a checkpoint
    assert not (out / "checkpoint.pt").exists()
