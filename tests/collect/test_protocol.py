"""The trial protocol: three examples per trial, the paper's ranges, determinism, labels."""

from __future__ import annotations

import math

import numpy as np
import pytest

from regrasp import fields as F
from regrasp.collect.labels import contact_fraction, tactile_contact
from regrasp.collect.protocol import CollectConfig, run_trial, sample_action
from regrasp.data.schema import ALL_FIELDS, IMAGE_FIELDS
from regrasp.sim.episode import gripper_frame_motion

CFG = CollectConfig(objects="tests", seed=3)


@pytest.fixture(scope="module")
def trials(world):
    return [run_trial(world, i, CFG) for i in range(4)]


def test_three_examples_per_trial_with_every_field(trials):
    for t in trials:
        assert [e["kind"] for e in t.examples] == ["grasp", "hold", "release"]
        for e in t.examples:
            assert set(ALL_FIELDS) <= set(e)
            for name in IMAGE_FIELDS:
                assert e[name].dtype == np.uint8 and e[name].ndim == 3
            assert e["trial_id"] == t.trial_id and e["object_name"] == t.object_name
            assert e["label_sim"] == t.success


def test_augmented_examples_are_the_papers(trials):
    for t in trials:
        grasp, hold, release = t.examples
        # hold: the state after the regrasp, zero motion, zero force change
        np.testing.assert_array_equal(hold["action"], np.zeros(5, np.float32))
        assert hold["force_before"] == hold["force_after"] == grasp["force_after"]
        # release: the grasp's pose and force, the same action, gel released
        np.testing.assert_allclose(release["pose"], grasp["pose"], atol=1e-3)  # servo sag only
        np.testing.assert_array_equal(release["action"], grasp["action"])
        # a later frame of the untouched gel: only the sensor's noise differs
        assert contact_fraction(release["tactile_left"], release["tactile_left_background"]) == 0
        assert not np.array_equal(release["tactile_left"], release["tactile_left_background"])
        assert grasp["action"][4] == pytest.approx(grasp["force_after"] - grasp["force_before"])
        # the action's motion is what the gripper did: hold's pose = grasp's pose + motion
        moved = hold["pose"] - grasp["pose"]
        np.testing.assert_allclose(moved, grasp["action"][:4], atol=4e-3)


def test_actions_within_the_papers_ranges():
    rng = np.random.default_rng(0)
    ws = CFG.sim.workspace
    for _ in range(500):
        pose = np.array([rng.uniform(-0.2, 0.2), 0.0, rng.uniform(0.01, 0.1), 0.0])
        motion, force = sample_action(rng, CFG.sim, pose)
        assert np.all(np.abs(motion[:3]) <= 0.02)
        assert abs(motion[3]) <= math.radians(17) + 1e-12
        assert 4.0 <= force <= 25.0
        assert pose[2] + motion[2] >= ws.z_range_m[0]  # never drives the pads into the table
        assert ws.x_range_m[0] <= pose[0] + motion[0] <= ws.x_range_m[1]


def test_gripper_frame_motion_rotates_with_yaw():
    np.testing.assert_allclose(gripper_frame_motion([0.01, 0.0, 0.02], 0.0), [0.01, 0, 0.02])
    np.testing.assert_allclose(
        gripper_frame_motion([0.01, 0.0, 0.0], math.pi / 2), [0, -0.01, 0], atol=1e-9
    )


def test_same_trial_id_same_examples(world, trials):
    again = run_trial(world, 2, CFG)
    for a, b in zip(trials[2].examples, again.examples, strict=True):
        for key in ALL_FIELDS:
            np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)
    assert not np.array_equal(trials[0].examples[0]["rgb"], trials[1].examples[0]["rgb"])


def test_outcomes_and_tactile_labels_are_informative(world):
    results = [run_trial(world, i, CollectConfig(seed=11)) for i in range(12)]
    outcomes = {r.success for r in results}
    assert outcomes == {True, False}  # neither degenerate nor constant
    agree = np.mean([r.examples[0]["label_sim"] == r.examples[0]["label_tactile"] for r in results])
    assert agree >= 0.75


def test_tactile_contact_detector():
    bg = np.full((120, 160, 3), 100, np.uint8)
    assert not tactile_contact(bg.copy(), bg)
    touched = bg.copy()
    touched[50:60, 70:90] += 30  # a 10 x 20 px patch
    assert tactile_contact(touched, bg)
    faint = bg.copy()
    faint[50:60, 70:90] += 2  # rounding-level change is not contact
    assert not tactile_contact(faint, bg)


def _same_examples(a: list[dict], b: list[dict]) -> None:
    """``a`` (a branch's examples) holds ``b``'s (a trial's) and, besides, which branch it
    is and which stored state it shares."""
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert set(x) - set(y) <= {F.BRANCH, F.STATE_KEY} and set(y) <= set(x)
        for key in y:
            np.testing.assert_array_equal(np.asarray(x[key]), np.asarray(y[key]), err_msg=key)


def test_one_branch_is_the_papers_trial_bit_for_bit(world):
    from regrasp.collect.protocol import run_branched_trial

    for trial_id in (0, 5):
        straight = run_trial(world, trial_id, CFG)
        (branch,) = run_branched_trial(world, trial_id, CFG, 1)
        assert (branch.success, branch.object_name) == (straight.success, straight.object_name)
        _same_examples(branch.examples, straight.examples)


def test_branches_share_the_state_and_each_runs_its_own_regrasp(world):
    """Branch 0 is the trial itself; every branch grasps from the same saved state (the same
    grasp images), opens to the same release state (checked against a fresh observation), and
    carries its own random regrasp and outcome."""
    from regrasp.collect.protocol import _first_grasp, run_branched_trial
    from regrasp.fields import IMAGE_FIELDS as STATE_IMAGES

    branches = run_branched_trial(world, 2, CFG, 3)
    _same_examples(branches[0].examples, run_trial(world, 2, CFG).examples)
    grasp = [b.examples[0] for b in branches]
    for g in grasp[1:]:
        for key in STATE_IMAGES:
            np.testing.assert_array_equal(g[key], grasp[0][key])
    actions = np.array([g[F.ACTION] for g in grasp])
    assert len({tuple(a) for a in actions}) == 3  # three different regrasps
    _first_grasp(world, 2, CFG)
    world.open()
    fresh = world.observe(False)
    for b in branches:
        for key in STATE_IMAGES:
            np.testing.assert_array_equal(b.examples[2][key], fresh[key], err_msg=key)
    with pytest.raises(ValueError, match="branches must be a whole number"):
        run_branched_trial(world, 2, CFG, 0)
