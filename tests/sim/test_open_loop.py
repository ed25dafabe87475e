"""The robot's open-loop errors (``regrasp.sim.open_loop``): the ideal world is the world of
before, outcome for outcome; the realistic world's errors have their configured statistics,
reach the robot's picture of the scene and its moves, and nothing of them reaches an
observation."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from regrasp import fields as F
from regrasp.errors import ConfigError
from regrasp.sim.config import (
    IDEAL,
    OpenLoopConfig,
    SimConfig,
    open_loop_config,
    with_world,
)
from regrasp.sim.open_loop import draw_error, repeatability_error, rotation_matrix

FIGURES = Path(__file__).parents[1] / "fixtures" / "ideal_world_figures.json"


def _recorded_figures(world) -> dict:
    """Cylinder episodes and one fixed regrasp from the learned policy's start, two easy
    objects x two evaluation placements (the body that recorded FIGURES)."""
    from regrasp.evaluate.episode import run_episode
    from regrasp.evaluate.run import episode_rng
    from regrasp.policy.baselines import CylinderPolicy
    from regrasp.sim.episode import approach_first_grasp, place_object, regrasp

    out = {}
    for name in ("green_tea_cup", "water_bottle"):
        for t in range(2):
            ep = run_episode(world, CylinderPolicy(sim=world.config), name, episode_rng(0, name, t))
            out[f"{name}/{t}/cylinder"] = [
                bool(ep.success),
                float(ep.force_n),
                [float(v) for v in world.object_position()],
                [float(v) for v in world.pose()],
            ]
            rng = episode_rng(0, name, t)
            place_object(world, name, rng)
            approach_first_grasp(world, rng)
            pose0 = [float(v) for v in world.pose()]
            step = regrasp(world, [0.004, -0.003, 0.002, 0.1], 12.0, lift=True)
            out[f"{name}/{t}/regrasp"] = [
                pose0,
                bool(step.success),
                [float(v) for v in world.object_position()],
            ]
    return out


@pytest.fixture(scope="module")
def easy_worlds():
    from regrasp.sim.objects import load_object_set
    from regrasp.sim.world import World

    easy = load_object_set("easy")
    worlds = {w: World(easy, with_world(None, w)) for w in ("ideal", "realistic")}
    yield worlds
    for w in worlds.values():
        w.close_renderer()


def _cpu_id() -> str:
    """Model name, family and model (/proc/cpuinfo): MuJoCo's contact floats may differ in
    their last bits from one CPU's vector units to another's."""
    keys = ("model name", "cpu family", "model")
    found: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() in keys and key.strip() not in found:
                found[key.strip()] = value.strip()
    except OSError:
        return "unknown"
    return "; ".join(
        f"{k} {found[k]}" if k != "model name" else found[k] for k in keys if k in found
    )


@pytest.mark.slow
def test_ideal_world_reproduces_the_recorded_outcomes_bit_for_bit(easy_worlds):
    """Recorded before the open-loop errors existed: on the CPU that recorded them every pose,
    object position and outcome is the same float in the ideal world (on another CPU the
    approach's poses, which no contact touches, to 0.01 mm: the depth render's last bits may
    differ there); the realistic world moves them."""
    figures = json.loads(FIGURES.read_text())
    recorded = {k: v for k, v in figures.items() if not k.startswith("_")}
    now = _recorded_figures(easy_worlds["ideal"])
    if _cpu_id() == figures["_cpu"]:
        assert now == recorded
    else:
        for key in (k for k in recorded if k.endswith("regrasp")):
            np.testing.assert_allclose(now[key][0], recorded[key][0], atol=1e-5, err_msg=key)
    realistic = _recorded_figures(easy_worlds["realistic"])
    for key in (k for k in recorded if k.endswith("regrasp")):
        assert np.abs(np.subtract(realistic[key][0], recorded[key][0])).max() > 1e-4, key


def test_error_draws_match_their_config():
    """Over 4,000 placements each error's per-axis mean is near 0 and its spread is its sigma
    (within 5%); the camera's rotation is in radians of the configured degrees."""
    cfg = OpenLoopConfig()
    draws = [draw_error(cfg, "cup", (0.001 * i, -0.002 * i, 0.1 * i)) for i in range(4000)]
    for attr, sigma in (
        ("camera_shift_m", cfg.camera_translation_sigma_m),
        ("camera_rotation_rad", math.radians(cfg.camera_rotation_sigma_deg)),
        ("arm_offset_m", cfg.arm_absolute_sigma_m),
    ):
        x = np.array([getattr(d, attr) for d in draws])
        assert np.abs(x.mean(axis=0)).max() < 4 * sigma / math.sqrt(len(x)), attr
        np.testing.assert_allclose(x.std(axis=0), sigma, rtol=0.05, err_msg=attr)
    rng = np.random.default_rng(0)
    landing = np.array([repeatability_error(cfg, rng) for _ in range(4000)])
    np.testing.assert_allclose(landing.std(axis=0), cfg.arm_repeatability_sigma_m, rtol=0.05)
    # a placement's draw is a function of it; another placement, another setup
    a, b = draw_error(cfg, "cup", (0.01, 0.02, 0.3)), draw_error(cfg, "cup", (0.01, 0.02, 0.3))
    assert np.array_equal(a.camera_shift_m, b.camera_shift_m)
    c = draw_error(cfg, "cup", (0.01, 0.02, 0.31))
    assert not np.array_equal(a.camera_shift_m, c.camera_shift_m)


def test_a_calibration_seed_fixes_one_calibration_for_every_placement():
    cfg = open_loop_config("realistic", calibration_seed=3)
    draws = [draw_error(cfg, n, (0.01 * i, 0.0, 0.0)) for i, n in enumerate(["a", "b", "c"])]
    for d in draws[1:]:
        assert np.array_equal(d.camera_shift_m, draws[0].camera_shift_m)
        assert np.array_equal(d.camera_rotation_rad, draws[0].camera_rotation_rad)
        assert not np.array_equal(d.arm_offset_m, draws[0].arm_offset_m)  # the arm's: per pose
    other = draw_error(open_loop_config("realistic", calibration_seed=4), "a", (0.0, 0.0, 0.0))
    assert not np.array_equal(other.camera_shift_m, draws[0].camera_shift_m)


def test_ideal_world_draws_no_error():
    assert draw_error(IDEAL, "cup", (0.01, 0.02, 0.3)).is_zero
    assert SimConfig().open_loop.world == "realistic"  # the default


def test_the_point_cloud_goes_through_the_believed_calibration(easy_worlds):
    """The realistic world's point cloud is the true one moved by the calibration error: a
    rotation about the camera plus a shift (exact depth, so both see the same pixels)."""
    ideal, real = easy_worlds["ideal"], easy_worlds["realistic"]
    for w in (ideal, real):
        w.reset("green_tea_cup", (0.02, -0.03, 0.4))
    err = real.open_loop_error
    assert not err.is_zero
    pos, _ = real.front_camera_pose()
    truth = ideal.scene_point_cloud(exact=True)
    seen = real.scene_point_cloud(exact=True)
    expected = (truth - pos) @ rotation_matrix(err.camera_rotation_rad).T + pos
    np.testing.assert_allclose(seen, expected + err.camera_shift_m, atol=1e-9)
    # the images show what is there: the same as the ideal world's
    np.testing.assert_array_equal(real.front_rgb(), ideal.front_rgb())


def test_moves_land_off_by_the_arm_error_and_the_readings_carry_none_of_it(easy_worlds):
    """An absolute move lands at the target plus the arm's offset; the robot's readings (its
    pose, the observation) say the target; a relative move's true displacement is the
    command to within its repeatability."""
    real = easy_worlds["realistic"]
    real.reset("green_tea_cup", (0.02, -0.03, 0.4))
    offset = real.open_loop_error.arm_offset_m
    sigma = real.config.open_loop.arm_repeatability_sigma_m
    target = np.array([-0.05, 0.05, 0.2, 0.3])
    real.move_to(target)
    np.testing.assert_allclose(real.commanded_pose(), target, atol=1e-12)
    servo = real.true_pose() - real.commanded_pose() - np.append(offset, 0.0)
    assert np.abs(servo[:3]).max() < 5 * sigma + 2e-5  # landing error + servo's settling
    obs = real.observe(depth=False)
    np.testing.assert_allclose(obs[F.POSE], real.pose())
    assert np.abs(obs[F.POSE][:3] - target[:3]).max() < 5 * sigma + 2e-5
    before = real.true_pose()
    real.move_relative(0.01, -0.005, 0.003, 0.0)
    moved = real.true_pose() - before
    np.testing.assert_allclose(real.commanded_pose(), target + [0.01, -0.005, 0.003, 0.0])
    assert np.abs(moved[:3] - [0.01, -0.005, 0.003]).max() < 2 * 5 * sigma + 4e-5


def test_a_saved_state_restores_the_errors(easy_worlds):
    real = easy_worlds["realistic"]
    real.reset("green_tea_cup", (0.02, -0.03, 0.4))
    real.move_to([0.0, 0.0, 0.2, 0.0])
    state, err, pose = real.get_state(), real.open_loop_error, real.pose()
    real.reset("green_tea_cup", (-0.04, 0.01, 1.0))
    assert not np.array_equal(real.open_loop_error.camera_shift_m, err.camera_shift_m)
    real.reset_to(state)
    assert np.array_equal(real.open_loop_error.camera_shift_m, err.camera_shift_m)
    assert np.array_equal(real.pose(), pose)


@pytest.mark.parametrize(
    "change, problem",
    [
        ({"camera_translation_sigma_m": -0.001}, "camera_translation_sigma_m"),
        ({"camera_translation_sigma_m": float("nan")}, "camera_translation_sigma_m"),
        ({"arm_absolute_sigma_m": 0.06}, "arm_absolute_sigma_m"),
        ({"camera_rotation_sigma_deg": 11.0}, "camera_rotation_sigma_deg"),
        ({"world": "perfect"}, "world"),
        ({"calibration_seed": -1}, "calibration_seed"),
        ({"world": "ideal"}, "every magnitude is 0"),
    ],
)
def test_bad_open_loop_values_are_refused_in_one_line(change, problem):
    d = SimConfig().to_dict()
    d["open_loop"].update(change)
    with pytest.raises(ConfigError, match=problem) as info:
        SimConfig.from_dict(d).validate()
    assert "\n" not in str(info.value)


def test_a_config_from_before_the_errors_reads_as_the_ideal_world():
    d = SimConfig().to_dict()
    del d["open_loop"]
    assert SimConfig.from_dict(d).open_loop == IDEAL


def test_a_bad_world_on_the_command_line_exits_2_in_one_line(tmp_path, capsys):
    from regrasp.cli.main import main

    out = tmp_path / "e"
    code = main(["evaluate", "--policy", "cylinder", "--world", "perfect", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "--world" in err and "\n" not in err
    assert not out.exists()


def test_the_env_takes_a_world():
    from regrasp.sim.env import RegraspEnv

    env = RegraspEnv(objects=str(Path(__file__).parents[1] / "fixtures" / "test_objects.yaml"))
    assert env.world.config.open_loop == OpenLoopConfig()  # realistic by default
    ideal = RegraspEnv(objects=env.object_set, world="ideal")
    assert ideal.world.config.open_loop == IDEAL
    with pytest.raises(ConfigError, match="world must be one of"):
        RegraspEnv(objects=env.object_set, world="perfect")


def test_an_absurd_magnitude_in_a_sim_config_file_exits_2_in_one_line(tmp_path, capsys):
    from regrasp.cli.main import main

    d = SimConfig().to_dict()
    d["open_loop"]["camera_rotation_sigma_deg"] = 45.0
    path = tmp_path / "sim.json"
    path.write_text(json.dumps(d))
    out = tmp_path / "e"
    args = ["evaluate", "--policy", "cylinder", "--sim-config", str(path), "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "camera_rotation_sigma_deg must be within [0, 10] degrees" in err and "\n" not in err
    assert str(path) in err and not out.exists()


def test_the_privileged_state_is_the_truth_and_the_belief_is_the_calibrations(easy_worlds):
    """The stored object pose is where the object is; the believed one is where the robot's
    calibration puts it, as it puts the point cloud (the truth in the ideal world); the
    gripper's true pose is where the gripper is, its reading off by the arm's error."""
    from regrasp.sim.objects import quat_to_mat
    from regrasp.sim.privileged import privileged_observation

    ideal, real = easy_worlds["ideal"], easy_worlds["realistic"]
    for w in (ideal, real):
        w.reset("green_tea_cup", (0.02, -0.03, 0.4))
    state = privileged_observation(real)
    p = real.object_position()
    np.testing.assert_allclose(state[F.OBJECT_POSE][:3], p, atol=1e-6)
    err = real.open_loop_error
    pos, _ = real.front_camera_pose()
    expected = (p - pos) @ rotation_matrix(err.camera_rotation_rad).T + pos + err.camera_shift_m
    np.testing.assert_allclose(state[F.OBJECT_POSE_BELIEVED][:3], expected, atol=1e-6)
    turn = rotation_matrix(err.camera_rotation_rad) @ quat_to_mat(real.object_quat())
    np.testing.assert_allclose(quat_to_mat(state[F.OBJECT_POSE_BELIEVED][3:]), turn, atol=1e-5)
    np.testing.assert_allclose(state[F.GRIPPER_POSE_TRUE], real.true_pose(), atol=1e-6)
    assert state[F.OBJECT_PROPERTIES][3] == pytest.approx(real.object.mass_kg)
    truth = privileged_observation(ideal)
    np.testing.assert_array_equal(truth[F.OBJECT_POSE_BELIEVED], truth[F.OBJECT_POSE])
