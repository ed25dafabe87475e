"""The privileged teacher: its features' geometry, its trees exactly as scikit-learn's, its
checkpoint, its training and its policy, and the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from conftest import TEST_OBJECTS
from regrasp import fields as F
from regrasp.cli.main import main
from regrasp.model.checkpoint import CheckpointError, load_checkpoint, model_from_checkpoint
from regrasp.model.teacher import FEATURE_NAMES, TreeTeacher, teacher_features

BOX = np.array([0.02, 0.05, 0.08, 0.3, 0.8, 0.0, 0.0, 0.0, 0.0], np.float32)  # half extents...
UPRIGHT = np.array([0.0, 0.0, 0.08, 1.0, 0.0, 0.0, 0.0])


def feature(x: np.ndarray, name: str) -> np.ndarray:
    return x[:, FEATURE_NAMES.index(name)]


def test_the_features_are_the_object_seen_from_where_the_regrasp_puts_the_fingers():
    grip = np.array([0.0, 0.0, 0.08, 0.0])
    actions = np.array(
        [
            [0.0, 0.0, 0.0, 0.0, 0.0],  # in place
            [0.01, 0.0, 0.0, 0.0, 5.0],  # 1 cm along the pads (+x at yaw 0), 5 N more
            [0.0, 0.0, 0.0, math.pi / 2, 0.0],  # a quarter turn
        ]
    )
    x = teacher_features(UPRIGHT, grip, BOX, actions, 10.0)
    assert x.shape == (3, len(FEATURE_NAMES))
    np.testing.assert_allclose(feature(x, "com_x_m"), [0.0, -0.01, 0.0], atol=1e-6)
    # the closing axis (gripper y) spans the box's y half extent, then after the turn its x
    np.testing.assert_allclose(feature(x, "extent_y_m"), [0.05, 0.05, 0.02], atol=1e-6)
    np.testing.assert_allclose(feature(x, "extent_x_m"), [0.02, 0.02, 0.05], atol=1e-6)
    np.testing.assert_allclose(feature(x, "inside_x_m"), [0.02, 0.01, 0.05], atol=1e-6)
    np.testing.assert_allclose(feature(x, "force_after_n"), [10.0, 15.0, 10.0])
    margin = 2 * 0.8 * np.array([10.0, 15.0, 10.0]) / (0.3 * 9.81)
    np.testing.assert_allclose(feature(x, "friction_margin"), margin, rtol=1e-5)
    # a quaternion and its negative are one orientation
    flipped = np.concatenate([UPRIGHT[:3], -UPRIGHT[3:]])
    np.testing.assert_array_equal(x, teacher_features(flipped, grip, BOX, actions, 10.0))


def test_the_trees_score_exactly_as_scikit_learn():
    from sklearn.ensemble import HistGradientBoostingClassifier

    rng = np.random.default_rng(0)
    x = rng.normal(size=(600, 5))
    x[rng.random(x.shape) < 0.05] = np.nan  # missing values take the trees' learned side
    y = ((np.nan_to_num(x[:, 0]) + 0.5 * np.nan_to_num(x[:, 1]) ** 2) > 0.3).astype(int)
    clf = HistGradientBoostingClassifier(max_iter=40, random_state=0).fit(x, y)
    teacher = TreeTeacher.from_sklearn(clf)
    probe = rng.normal(size=(300, 5))
    probe[rng.random(probe.shape) < 0.05] = np.nan
    np.testing.assert_allclose(teacher.probability(probe), clf.predict_proba(probe)[:, 1], 1e-9)
    again = TreeTeacher.from_state(teacher.state())  # through the checkpoint's tensors
    np.testing.assert_array_equal(again.probability(probe), teacher.probability(probe))


@pytest.fixture(scope="module")
def teacher(branched_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("teacher") / "t"
    args = ["train", str(branched_dataset), "--variant", "privileged", "--out", str(out)]
    assert main(args) == 0
    return out


def test_a_teacher_trains_on_privileged_data_and_reports_its_figures(teacher, capsys):
    import json

    m = json.loads((teacher / "metrics.json").read_text())
    assert m["variant"] == "privileged" and m["train_examples"] + m["val_examples"] == 48
    assert 0.0 <= m["val_accuracy"] <= 1.0 and "val_choice" in m
    ckpt = load_checkpoint(teacher)
    assert ckpt["variant"] == "privileged" and ckpt["schema_version"] == 5
    assert isinstance(model_from_checkpoint(ckpt), TreeTeacher)


def test_a_teacher_refuses_data_without_the_privileged_state(small_dataset, tmp_path, capsys):
    out = tmp_path / "t"
    assert main(["train", str(small_dataset), "--variant", "privileged", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "schema 5" in err and "is schema 3" in err and "\n" not in err
    assert not (out / "checkpoint.pt").exists()


def test_an_altered_teacher_checkpoint_is_refused(teacher, tmp_path):
    ckpt = torch.load(teacher / "checkpoint.pt", weights_only=True)
    ckpt["model"]["value"][3] += 1.0
    torch.save(ckpt, tmp_path / "bad.pt")
    with pytest.raises(CheckpointError, match="'value' fails its checksum"):
        load_checkpoint(tmp_path / "bad.pt")


def test_the_planner_asks_the_teacher_with_the_simulators_state(teacher, tmp_path):
    out = tmp_path / "eval"
    args = ["evaluate", "--objects", str(TEST_OBJECTS), "--policy", "learned", "--trials", "1"]
    assert main([*args, "--checkpoint", str(teacher), "--out", str(out), "--no-progress"]) == 0
    assert (out / "metrics.json").is_file()


def test_the_teacher_refuses_an_observation_without_the_simulators_state(teacher):
    from regrasp.errors import RegraspError
    from regrasp.policy.build import build_policy

    policy = build_policy(str(teacher))
    obs = {F.POSE: np.zeros(4), F.FORCE: np.array([10.0])}
    with pytest.raises(RegraspError, match="reads the simulator's state"):
        policy.score_fn(obs)
    with pytest.raises(Exception, match="privileged teacher: use learned"):
        build_policy(str(teacher), name="random")
