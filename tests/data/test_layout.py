"""A shard's layout is checked, not only its bytes (``regrasp.data.layout``): each rule
broken the way a damaged or hand-edited shard breaks it is named in one line, by the
reader, by `dataset verify`, by `train` (which trains on nothing) and by a resumed
collection (which quarantines the shard and makes its trials again)."""

from __future__ import annotations

import json
import shutil

import h5py
import numpy as np
import pytest
from tests.conftest import TEST_OBJECTS

from regrasp import fields as F
from regrasp.cli.main import EXIT_INPUT, main
from regrasp.data.dataset import GraspDataset
from regrasp.data.schema import IMAGE_FIELDS
from regrasp.data.shards import (
    BROKEN_SUFFIX,
    DatasetError,
    list_shards,
    open_shard,
    verify_shard,
    write_shard,
)


def branched_examples(trials: int = 2, k: int = 2, privileged: bool = True) -> list[dict]:
    """A branched collection's rows: per trial and branch, grasp / hold / release; the grasp
    and release states shared by a trial's branches (stored once); with ``privileged`` each
    state's privileged fields (schema 5), else none (schema 4)."""
    rng = np.random.default_rng(0)
    out = []
    for t in range(trials):
        for b in range(k):
            for kind in ("grasp", "hold", "release"):
                e = {
                    name: rng.integers(0, 256, (12, 16, 3), dtype=np.uint8) for name in IMAGE_FIELDS
                }
                e.update(
                    pose=np.zeros(4, np.float32),
                    action=np.zeros(5, np.float32),
                    action_gripper_frame=np.zeros(3, np.float32),
                    force_before=np.float32(5),
                    force_after=np.float32(6),
                    label_sim=b % 2,
                    label_tactile=1,
                    trial_id=t,
                    seed=7,
                    gel=0,
                    kind=kind,
                    object_name="cup",
                    branch=b,
                )
                if privileged:
                    e[F.OBJECT_POSE] = np.array([0, 0, 0.05, 1, 0, 0, 0], np.float32)
                    e[F.OBJECT_POSE_BELIEVED] = np.array([0.001, 0, 0.05, 1, 0, 0, 0], np.float32)
                    e[F.GRIPPER_POSE_TRUE] = np.array([0, 0, 0.06, 0.3], np.float32)
                if kind != "hold":
                    e[F.STATE_KEY] = (t, kind)
                out.append(e)
    return out


@pytest.fixture
def shard(tmp_path):
    path = tmp_path / "shard-0000000-0002.h5"
    write_shard(path, branched_examples(), {"collect_config": {"branches": 2}})
    return path


def _replace(path, name, values):
    with h5py.File(path, "a") as f:
        del f[name]
        f.create_dataset(name, data=values)


def test_a_written_shard_keeps_every_rule(shard):
    with open_shard(shard) as f:
        assert f.attrs["schema_version"] == 5 and f[F.OBJECT_POSE].shape == (12, 7)
    assert verify_shard(shard) is None


def test_a_branched_shard_without_privileged_fields_is_schema_4_and_still_reads(tmp_path):
    path = tmp_path / "shard-0000000-0002.h5"
    write_shard(path, branched_examples(privileged=False), {"collect_config": {"branches": 2}})
    with open_shard(path) as f:
        assert f.attrs["schema_version"] == 4 and F.OBJECT_POSE not in f
    assert verify_shard(path) is None
    _drop(path, F.STATE_ROW)  # and is still held to schema 4's rules
    assert "schema 4 needs the field 'state_row'" in verify_shard(path)


@pytest.mark.parametrize(
    "damage, rule",
    [
        (lambda p: _drop(p, F.STATE_ROW), "schema 5 needs the field 'state_row', which is missing"),
        (lambda p: _drop(p, F.BRANCH), "schema 5 needs the field 'branch', which is missing"),
        (
            lambda p: _drop(p, F.OBJECT_POSE),
            "schema 5 needs the field 'object_pose_true', which is missing",
        ),
        (
            lambda p: _reshape(p, F.GRIPPER_POSE_TRUE, (12, 2, 2)),
            "field 'gripper_pose_true' must be float32 (N, 4), is float32 (12, 2, 2)",
        ),
        (
            lambda p: _set(p, F.OBJECT_POSE_BELIEVED, 7, np.full(7, np.nan, np.float32)),
            "field 'object_pose_believed': row 7 is not finite",
        ),
        (
            lambda p: _set(p, F.STATE_ROW, 3, 999),
            "row 3 points to row 999, outside the shard's 12 rows",
        ),
        (lambda p: _set(p, F.STATE_ROW, 3, -1), "row 3 points to row -1, outside"),
        (
            lambda p: _shorten(p, F.STATE_ROW),
            "one entry per row: 'trial_id' has 12, 'state_row' 11",
        ),
        (lambda p: _set(p, F.STATE_ROW, 0, 3), "row 0 points to row 3, after it"),
        (
            lambda p: _set(p, F.STATE_ROW, 5, 3),
            "row 5 points to row 3, which holds no state's images (it points to row 0)",
        ),
        (
            lambda p: _set(p, F.STATE_ROW, 11, 2),
            "row 11 (release of trial 1) points to row 2 (release of trial 0), another state",
        ),
        (lambda p: _set(p, F.BRANCH, 4, 2), "field 'branch': row 4 is 2, must be 0..1"),
        (lambda p: _set(p, F.BRANCH, 4, -3), "field 'branch': row 4 is -3, must be 0..1"),
        (
            lambda p: _retype(p, F.STATE_ROW, np.float64),
            "field 'state_row' must be int64 (N), is float64",
        ),
        (
            lambda p: _retype(p, F.POSE, np.float64),
            "field 'pose' must be float32 (N, 4), is float64",
        ),
        (
            lambda p: _reshape(p, F.ACTION, (12, 4)),
            "field 'action' must be float32 (N, 5), is float32 (12, 4)",
        ),
        (lambda p: _reshape(p, F.RGB, (12, 12, 16)), "field 'rgb' must be uint8 (N, H, W, 3)"),
        (lambda p: _set(p, F.KIND, 2, b"lift"), "field 'kind' holds ['lift']"),
        (lambda p: _set(p, F.LABEL_SIM, 2, 7), "field 'label_sim' must be 0 or 1 in every row"),
        (lambda p: _shorten(p, F.LABEL_TACTILE), "'label_tactile' 11"),
    ],
)
def test_each_broken_rule_is_named_in_one_line(shard, damage, rule):
    damage(shard)
    with pytest.raises(DatasetError) as info:
        open_shard(shard)
    message = str(info.value)
    assert rule in message and message.startswith(str(shard)) and "\n" not in message
    problem = verify_shard(shard)
    assert problem is not None and rule in problem and "trials 0-1" in problem


def _drop(path, name):
    with h5py.File(path, "a") as f:
        del f[name]


def _set(path, name, row, value):
    with h5py.File(path, "a") as f:
        f[name][row] = value


def _shorten(path, name):
    with h5py.File(path, "r") as f:
        values = f[name][:-1]
    _replace(path, name, values)


def _retype(path, name, dtype):
    with h5py.File(path, "r") as f:
        values = f[name][:].astype(dtype)
    _replace(path, name, values)


def _reshape(path, name, shape):
    with h5py.File(path, "r") as f:
        values = f[name][:]
    _replace(path, name, np.resize(values, shape).astype(values.dtype))


def test_branches_without_a_collection_config_need_only_be_non_negative(tmp_path):
    path = tmp_path / "shard-0000000-0002.h5"
    write_shard(path, branched_examples(k=3), {})
    open_shard(path).close()  # branch 2 is fine: no K to hold it to
    _set(path, F.BRANCH, 0, -1)
    with pytest.raises(DatasetError, match="row 0 is -1, must be 0 or more"):
        open_shard(path)


@pytest.fixture
def damaged(branched_dataset, tmp_path):
    """A copy of the branched collection with its first shard's state_row deleted."""
    out = tmp_path / "d"
    shutil.copytree(branched_dataset, out)
    first = list_shards(out)[0]
    original = first.read_bytes()
    _drop(first, F.STATE_ROW)
    return out, first, original


def test_verify_train_and_the_reader_refuse_a_shard_that_breaks_a_rule(damaged, tmp_path, capsys):
    out, first, _ = damaged
    assert main(["dataset", "verify", str(out)]) == EXIT_INPUT
    printed = capsys.readouterr().out
    assert f"problem: {first}" in printed and "'state_row', which is missing" in printed
    with pytest.raises(DatasetError, match=f"{first.name}: schema 5 needs the field 'state_row'"):
        GraspDataset(out)
    model = tmp_path / "m"
    args = ["train", str(out), "--out", str(model), "--preset", "tiny", "--iterations", "2"]
    assert main(args) == EXIT_INPUT
    err = capsys.readouterr().err.strip()
    assert "state_row" in err and first.name in err and "\n" not in err
    assert not (model / "checkpoint.pt").exists()


def test_a_resumed_collection_quarantines_the_shard_and_makes_its_trials_again(damaged, capsys):
    out, first, original = damaged
    config = json.loads((out / "collection.json").read_text())["collect_config"]
    args = ["collect", "--objects", str(TEST_OBJECTS), "--trials", "4", "--seed", "7"]
    args += ["--shard-trials", "2", "--branches", str(config["branches"]), "--out", str(out)]
    assert main([*args, "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "quarantined" in err and first.name in err and "state_row" in err
    assert (out / (first.name + BROKEN_SUFFIX)).is_file()
    assert first.read_bytes() == original  # made again, byte for byte
    assert main(["dataset", "verify", str(out)]) == 0
