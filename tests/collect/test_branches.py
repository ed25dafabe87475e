"""`regrasp collect --branches K`: K labelled regrasps per first grasp, the state's images
stored once with each state's privileged fields (schema 5), read back as K full examples,
never split apart; K = 1 writes the paper's protocol as schema 3."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from conftest import TEST_OBJECTS
from regrasp import fields as F
from regrasp.cli.main import main
from regrasp.collect.protocol import CollectConfig, OnPolicyConfig
from regrasp.data.dataset import GraspDataset
from regrasp.data.shards import list_shards, verify_shard
from regrasp.data.splits import split_trials
from regrasp.errors import ConfigError


@pytest.fixture(scope="module")
def branched(tmp_path_factory):
    root = tmp_path_factory.mktemp("branched")
    base = ["collect", "--objects", str(TEST_OBJECTS), "--trials", "2", "--no-progress"]
    assert main([*base, "--branches", "3", "--out", str(root / "k3")]) == 0
    assert main([*base, "--out", str(root / "k1")]) == 0
    return root


def test_each_state_carries_k_labelled_regrasps(branched, capsys):
    ds = GraspDataset(branched / "k3", kinds=("grasp",))
    assert len(ds) == 6  # 2 states x 3 branches
    by_trial = {}
    for i in range(len(ds)):
        item = ds[i]
        by_trial.setdefault(item[F.TRIAL_ID], []).append(item)
    for items in by_trial.values():
        assert sorted(it[F.BRANCH] for it in items) == [0, 1, 2]
        for it in items[1:]:  # one state, read back in full for every branch
            for key in F.IMAGE_FIELDS:
                assert np.array_equal(it[key].numpy(), items[0][key].numpy()), key
        assert len({tuple(it[F.ACTION].tolist()) for it in items}) == 3
    assert main(["dataset", "info", str(branched / "k3")]) == 0
    assert "2 states, 6 labelled regrasps" in capsys.readouterr().out


def test_the_state_images_are_stored_once(branched):
    (shard,) = list_shards(branched / "k3")
    with h5py.File(shard) as f:
        assert int(f.attrs["schema_version"]) == 5
        rows = f[F.STATE_ROW][:]
        kinds = f[F.KIND][:].astype(str)
        shared = rows != np.arange(len(rows))
        assert set(kinds[shared]) == {"grasp", "release"}  # hold states are each branch's own
        assert shared.sum() == 2 * 2 * 2  # 2 states x (grasp, release) x 2 later branches
        assert not f[F.TACTILE["left"]][np.nonzero(shared)[0][0]].any()  # nothing stored there
    assert verify_shard(shard) is None
    k1 = list_shards(branched / "k1")[0].stat().st_size
    assert shard.stat().st_size < 2.5 * k1  # 3x the regrasps, well under 3x the bytes


def test_each_state_keeps_its_privileged_fields(branched):
    """The branches of a state share its true object and gripper poses; each hold state is
    its own, where the regrasp moved the gripper; the believed object pose is off the true
    one by the calibration error alone (millimetres)."""
    (shard,) = list_shards(branched / "k3")
    with h5py.File(shard) as f:
        kinds, trials = f[F.KIND][:].astype(str), f[F.TRIAL_ID][:]
        obj, believed = f[F.OBJECT_POSE][:], f[F.OBJECT_POSE_BELIEVED][:]
        true, read, action = f[F.GRIPPER_POSE_TRUE][:], f[F.POSE][:], f[F.ACTION][:]
    for t in set(trials.tolist()):
        for kind in ("grasp", "release"):
            rows = np.nonzero((trials == t) & (kinds == kind))[0]
            assert len(rows) == 3 and (obj[rows] == obj[rows[0]]).all()
        grasp = np.nonzero((trials == t) & (kinds == "grasp"))[0]
        hold = np.nonzero((trials == t) & (kinds == "hold"))[0]
        moved = true[hold, :2] - true[grasp, :2]  # the regrasp's motion, landed within 2 cm
        assert np.abs(moved - action[grasp, :2]).max() < 0.02
    assert np.abs(true[:, :3] - read[:, :3]).max() < 0.01  # the arm's error: millimetres
    assert 0 < np.abs(believed[:, :3] - obj[:, :3]).max() < 0.02  # the realistic world's


def test_one_branch_is_the_papers_schema_3(branched):
    with h5py.File(list_shards(branched / "k1")[0]) as f:
        assert int(f.attrs["schema_version"]) == 3
        assert F.BRANCH not in f and F.STATE_ROW not in f and F.OBJECT_POSE not in f
    meta = json.loads((branched / "k1" / "collection.json").read_text())
    assert meta["schema_version"] == 3 and "branches" not in meta["collect_config"]


def test_the_branches_of_a_state_never_straddle_a_split(branched):
    ds = GraspDataset(branched / "k3")
    trials = ds.trial_keys()
    assert len(trials) == 18 and len(set(trials)) == 2  # the branches share their trial key
    for seed in range(4):
        mask = split_trials(trials, 0.5, seed, salt=1)
        assert not set(trials[mask]) & set(trials[~mask])


def test_branches_out_of_range_and_depth_without_policy_are_refused(tmp_path, capsys):
    base = ["collect", "--objects", str(TEST_OBJECTS), "--trials", "1", "--out", str(tmp_path)]
    assert main([*base, "--branches", "0"]) == 2
    assert "--branches must be a whole number in [1, 256]" in capsys.readouterr().err
    assert main([*base, "--branches", "2", "--max-depth", "3"]) == 2
    assert "--max-depth needs --policy and --branches K >= 2" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="max_depth"):
        OnPolicyConfig(max_depth=11)
    assert main([*base, "--branches", "2", "--force-sweep", "2"]) == 2
    assert "--force-sweep must be a whole number in [0, branches - 1 = 1]" in (
        capsys.readouterr().err
    )
    assert not any(tmp_path.iterdir())  # refused before anything is written


def test_a_force_sweep_regrasps_in_place_across_the_force_range(world):
    """The last S branches regrasp in place, one force in each of S equal intervals of the
    paper's range; the branches before them are those of a collection without the sweep."""
    from regrasp.collect.protocol import run_branched_trial

    plain = CollectConfig(objects=str(TEST_OBJECTS), seed=3, branches=4)
    swept = CollectConfig(objects=str(TEST_OBJECTS), seed=3, branches=4, force_sweep=2)
    a = [r.examples[0] for r in run_branched_trial(world, 0, plain, 4)]
    b = [r.examples[0] for r in run_branched_trial(world, 0, swept, 4)]
    for x, y in zip(a[:2], b[:2], strict=True):  # the random branches, unchanged
        assert np.array_equal(x[F.ACTION], y[F.ACTION]) and x[F.LABEL_SIM] == y[F.LABEL_SIM]
    low, high = world.config.action_ranges().force_range_n
    middle = (low + high) / 2
    assert np.any(a[2][F.ACTION][:4] != 0)  # without the sweep: random motions there
    for g, (lo, hi) in zip(b[2:], [(low, middle), (middle, high)], strict=True):
        assert np.array_equal(g[F.ACTION][:4], np.zeros(4))  # in place
        assert lo <= g[F.FORCE_AFTER] <= hi
    assert "force_sweep" not in plain.to_dict() and swept.to_dict()["force_sweep"] == 2


class ScriptedPolicy:
    """Starts where the collection would, then regrasps by +1 cm in x at 20 N each time;
    asks to lift at its ``lift_at``-th decision."""

    name = "scripted"

    def __init__(self, world, lift_at: int = 99):
        self.world, self.lift_at, self.acts, self.starts = world, lift_at, 0, 0

    def reset(self) -> None:
        self.acts = 0

    def start(self, cloud, camera, rng):
        from regrasp.sim.cylinder import fitted_cylinder
        from regrasp.sim.episode import first_grasp_pose

        self.starts += 1
        return first_grasp_pose(fitted_cylinder(cloud, camera, rng), rng, self.world.config)

    def act(self, obs, rng):
        from regrasp.policy.base import Action

        self.acts += 1
        motion = np.array([0.0 if self.acts == 1 else 0.01, 0.0, 0.0, 0.0])
        return Action(motion, 20.0, lift=self.acts >= self.lift_at)


@pytest.mark.parametrize("lift_at", [99, 2])
def test_on_policy_branches_start_where_the_policy_goes(world, lift_at):
    """The policy's closes come first (the first close and up to max_depth regrasps, fewer
    when it would lift); branch 0 is its next choice, the other branches random ones."""
    from regrasp.collect.onpolicy import run_policy_branched_trial

    on_policy = OnPolicyConfig(exploration=0.0, max_depth=3)
    cfg = CollectConfig(objects=str(TEST_OBJECTS), seed=7, branches=3, on_policy=on_policy)
    policy = ScriptedPolicy(world, lift_at)
    results = run_policy_branched_trial(world, 0, cfg, policy)
    assert len(results) == 3 and policy.starts == 1
    grasps = [r.examples[0] for r in results]
    assert [g[F.BRANCH] for g in grasps] == [0, 1, 2]
    for g in grasps[1:]:  # one state, three different regrasps of it
        assert np.array_equal(g[F.POSE], grasps[0][F.POSE])
        assert not np.array_equal(g[F.ACTION], grasps[0][F.ACTION])
    closes = policy.acts - 1  # the choice is its last decision
    assert closes == (1 if lift_at == 2 else 3)  # 3: trial 0's depth; 1: it would lift next
    assert np.allclose(grasps[0][F.ACTION][:4], [0.01, 0, 0, 0], atol=1e-6)  # its choice
    assert grasps[0][F.FORCE_AFTER] == pytest.approx(20.0)


def test_an_on_policy_round_with_branches(tmp_path, capsys, tiny_model):
    out = tmp_path / "d"
    args = ["collect", "--objects", str(TEST_OBJECTS), "--trials", "1", "--no-progress"]
    more = ["--branches", "2", "--policy", str(tiny_model), "--max-depth", "1", "--out", str(out)]
    assert main([*args, *more]) == 0
    meta = json.loads((out / "collection.json").read_text())["collect_config"]
    assert meta["branches"] == 2 and meta["on_policy"]["max_depth"] == 1
    assert main(["dataset", "info", str(out)]) == 0
    assert "1 state, 2 labelled regrasps" in capsys.readouterr().out


def test_a_checkpoint_records_its_datas_schema(branched, tiny_model):
    """Trained on unbranched data a checkpoint says schema 3, so a regrasp that reads only
    versions 2 and 3 still reads it; the training data's schema is the newest of its folders'."""
    from regrasp.model.checkpoint import load_checkpoint
    from regrasp.train.setup import data_schema_version

    assert load_checkpoint(tiny_model)["schema_version"] == 3
    k1, k3 = branched / "k1", branched / "k3"
    assert [data_schema_version(r) for r in ([k1], [k3], [k1, k3])] == [3, 5, 5]
