"""Gymnasium conformance in the spirit of dm_control's suite tests and gymnasium's check_env."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import regrasp.sim  # noqa: F401  (registers regrasp/Regrasp-v0)
from regrasp.fields import OBSERVATION_KEYS as OBS_KEYS
from regrasp.sim.env import RegraspEnv

ACTION = np.array([0.005, -0.004, -0.003, 0.1, 12.0, 0.0], dtype=np.float32)
LIFT = np.array([0.0, 0.0, 0.0, 0.0, 20.0, 1.0], dtype=np.float32)


@pytest.fixture(scope="module")
def env(test_objects):
    e = RegraspEnv(objects=test_objects, max_regrasps=3)
    yield e
    e.close()


def _assert_obs_valid(env, obs):
    assert set(obs) == set(OBS_KEYS)
    assert env.observation_space.contains(obs)
    for key, value in obs.items():
        space = env.observation_space[key]
        assert value.dtype == space.dtype and value.shape == space.shape, key
        assert np.all(np.isfinite(value)), key


def test_registered_and_makeable(test_objects):
    e = gym.make("regrasp/Regrasp-v0", objects=test_objects)
    assert isinstance(e.unwrapped, RegraspEnv)
    e.close()


def test_gymnasium_check_env(env):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    # Actions are in physical units (m, rad, N) on purpose; anything else is a finding.
    others = [str(w.message) for w in caught if "symmetric and normalized" not in str(w.message)]
    assert not others, others


def test_observations_match_spec_vary_and_do_not_share_memory(env):
    # seed 2 starts 1.3 cm off the cup's axis at a pad edge, where the close squeezes it
    # out (a known artefact: docs/sim.md); this test is about the observations.
    obs0, info = env.reset(seed=3, options={"object": "cup"})
    _assert_obs_valid(env, obs0)
    assert info["object"] == "cup"
    assert obs0["force"][0] == 0.0  # starts with open fingers
    obs1, reward, terminated, truncated, info = env.step(ACTION)
    _assert_obs_valid(env, obs1)
    assert reward == 0.0 and not terminated and not truncated
    assert obs1["force"][0] == pytest.approx(12.0)
    assert not np.array_equal(obs0["tactile_left"], obs1["tactile_left"])  # now in contact
    assert not np.array_equal(obs0["pose"], obs1["pose"])
    for key in OBS_KEYS:
        assert not np.shares_memory(obs0[key], obs1[key]), key
    snapshot = {k: v.copy() for k, v in obs1.items()}
    obs2, *_ = env.step(ACTION)
    for key in OBS_KEYS:  # stepping never writes into an observation already returned
        np.testing.assert_array_equal(obs1[key], snapshot[key])
        assert not np.shares_memory(obs1[key], obs2[key])


def test_lift_terminates_with_the_outcome(env):
    env.reset(
        seed=2,
        options={
            "object": "cup",
            "object_pose": (0.0, 0.0, 0.0),
            "gripper_pose": (0.0, 0.0, 0.05, 0.0),
        },
    )
    _, reward, terminated, truncated, info = env.step(LIFT)
    assert terminated and not truncated and reward == 1.0 and info["success"] is True
    with pytest.raises(RuntimeError, match="reset"):
        env.step(ACTION)


def test_regrasp_limit_truncates(env):
    env.reset(seed=5, options={"object": "ball"})
    flags = [env.step(np.array([0, 0, 0, 0.05, 8.0, 0.0], np.float32))[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_same_seed_same_trajectory(env):
    def run(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(2):
            out.append(env.step(ACTION)[0])
        return out

    a, b, c = run(11), run(11), run(12)
    for oa, ob in zip(a, b, strict=True):
        for key in OBS_KEYS:
            np.testing.assert_array_equal(oa[key], ob[key], err_msg=key)
    assert not np.array_equal(a[0]["rgb"], c[0]["rgb"])


@pytest.mark.parametrize(
    "action, match",
    [
        ([0.03, 0, 0, 0, 10, 0], "dx_m = 0.03 is outside"),
        ([0, 0, 0, 0.5, 10, 0], "dyaw_rad"),
        ([0, 0, 0, 0, 3.0, 0], "force_n = 3 is outside"),
        ([0, 0, 0, 0, float("nan"), 0], "finite"),
        ([0, 0, 0, 0, 10], "shape"),
    ],
)
def test_bad_actions_raise_and_leave_state_unchanged(env, action, match):
    env.reset(seed=3, options={"object": "cup", "gripper_pose": (0.0, 0.0, 0.025, 0.0)})
    before = env.unwrapped.world.get_state()["physics"].copy()
    with pytest.raises(ValueError, match=match):
        env.step(np.asarray(action, dtype=np.float32))
    np.testing.assert_array_equal(env.unwrapped.world.get_state()["physics"], before)


def test_a_motion_into_the_table_is_cut_as_in_evaluation(env):
    """The env runs the evaluation's regrasp step: the pads stop at the workspace's floor."""
    env.reset(seed=3, options={"object": "cup", "gripper_pose": (0.0, 0.0, 0.025, 0.0)})
    z_min = env.unwrapped.world.config.workspace.z_range_m[0]
    _, _, _, _, info = env.step(np.array([0, 0, -0.02, 0, 10, 0], np.float32))
    assert info["motion"][2] == pytest.approx(z_min - 0.025, abs=2e-6)
    assert env.unwrapped.world.commanded_pose()[2] >= z_min


@pytest.mark.parametrize("force", [25.0000005, 3.9999995])
def test_a_force_within_the_tolerance_is_cut_to_the_range(env, force):
    env.reset(seed=3, options={"object": "cup", "gripper_pose": (0.0, 0.0, 0.025, 0.0)})
    _, _, _, _, info = env.step(np.array([0, 0, 0, 0, force, 0], np.float64))
    assert info["force_n"] == float(np.clip(force, 4.0, 25.0))


def test_default_start_is_the_evaluations(env):
    """Without options the object is placed and the gripper posed as an evaluation does:
    the same random stream gives the same first pose as regrasp.sim.episode."""
    from regrasp.sim.episode import first_grasp_pose, fit_cylinder_now, place_object

    obs, _ = env.reset(seed=4, options={"object": "cup"})
    world = env.unwrapped.world
    rng = np.random.default_rng(4)  # what gymnasium seeds np_random with
    place_object(world, "cup", rng)
    pose = first_grasp_pose(fit_cylinder_now(world, rng), rng, world.config)
    np.testing.assert_allclose(obs["pose"], pose, atol=3e-3)  # servo error only


def test_unknown_reset_option_is_an_error(env):
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"objekt": "cup"})


def test_render_rgb_array_shows_camera_and_both_gelsights(test_objects):
    e = RegraspEnv(objects=test_objects, render_mode="rgb_array")
    e.reset(seed=0, options={"object": "cup"})
    frame = e.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[1] > 4 * frame.shape[0]  # five tiles side by side
    e.close()
    with pytest.raises(ValueError, match="render_mode"):
        RegraspEnv(objects=test_objects, render_mode="human")
