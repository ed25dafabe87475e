"""`regrasp run-hw --dry-run`: the learned policy through the hardware interfaces, sensors
reading recorded frames, the gripper's and the arm's commands printed."""

from __future__ import annotations

import json
import struct

import numpy as np
import yaml
from PIL import Image
from scene import INTRINSICS, camera_to_table, depth_image_m, gel_frame

from regrasp.cli.main import main
from regrasp.hw import wsg50 as W


def _hardware_yaml(root, checkpoint, **extra) -> str:
    for side in ("left", "right"):
        (root / side).mkdir()
        for i, contact in enumerate((False, True, True)):
            Image.fromarray(gel_frame(contact)).save(root / side / f"{i}.png")
    (root / "color").mkdir()
    Image.fromarray(np.full((96, 128, 3), 90, np.uint8)).save(root / "color" / "0.png")
    (root / "depth").mkdir()
    pose = camera_to_table()
    np.save(root / "depth" / "0.npy", np.round(depth_image_m(pose) * 1000).astype(np.uint16))
    cfg = {
        "checkpoint": str(checkpoint),
        "object_name": "box",
        "episodes": 2,
        "max_regrasps": 2,
        "gripper": {"speed_mm_s": 60},
        "gelsight_left": {"source": {"recorded": "left"}, "crop_px": [2, 2, 4, 4]},
        "gelsight_right": {"source": {"recorded": "right"}},
        "camera": {
            "color": {"recorded": "color"},
            "depth": {"recorded": "depth"},
            "intrinsics": list(INTRINSICS),
            "camera_to_table": pose.tolist(),
        },
        "arm": {"start_pose": [0.0, 0.0, 0.3, 0.0]},
        **extra,
    }
    path = root / "robot.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


def test_dry_run_drives_the_learned_policy(tmp_path, tiny_model, capsys):
    config = _hardware_yaml(tmp_path, tiny_model)
    out = tmp_path / "run"
    assert main(["run-hw", config, "--out", str(out), "--dry-run"]) == 0
    printed = capsys.readouterr().out
    episodes = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(episodes) == 2 and all(e["object_name"] == "box" for e in episodes)
    assert all(1 <= len(e["actions"]) <= 3 for e in episodes)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 2 and summary["dry_run"] is True
    assert printed.count("wsg50 homing") == 1 and "arm move_to" in printed
    grasps = [line for line in printed.splitlines() if line.startswith("wsg50 grasp ")]
    closes = sum(len(e["actions"]) for e in episodes)
    assert len(grasps) == closes
    # each printed frame is a valid WSG-50 message
    for line in printed.splitlines():
        if line.startswith("wsg50 "):
            frame = bytes.fromhex(line.split("[")[1].rstrip("]"))
            assert frame[:3] == W.PREAMBLE and W.crc16(frame) == 0
    # the first grasp: above the table, in the workspace, near the box (cylinder fit)
    first = [line for line in printed.splitlines() if line.startswith("arm move_to")][1]
    x_cm = float(first.split("x ")[1].split(" cm")[0])
    assert abs(x_cm - 2.0) < 3.0
    forces = [
        struct.unpack("<f", bytes.fromhex(line.split("[")[1].rstrip("]"))[6:10])[0]
        for line in printed.splitlines()
        if "set_force_limit" in line
    ]
    assert all(W.FORCE_N[0] <= f <= W.FORCE_N[1] for f in forces)
    # run again into the folder: its episodes are kept and added to
    assert main(["run-hw", config, "--out", str(out), "--dry-run", "--episodes", "1"]) == 0
    lines = (out / "episodes.jsonl").read_text().splitlines()
    assert [json.loads(line)["episode"] for line in lines] == [0, 1, 2]
    assert json.loads((out / "summary.json").read_text())["episodes"] == 3


def test_bad_hardware_configs_are_one_line(tmp_path, tiny_model, capsys):
    config = _hardware_yaml(tmp_path, tiny_model, gripers={"host": "x"})
    assert main(["run-hw", config, "--out", str(tmp_path / "o"), "--dry-run"]) == 2
    assert "unknown key 'gripers'" in capsys.readouterr().err
    (tmp_path / "robot.yaml").write_text("checkpoint: m\nepisodes: many\n")
    assert main(["run-hw", config, "--out", str(tmp_path / "o"), "--dry-run"]) == 2
    assert "episodes: expected int, got 'many'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_without_gripper_or_arm_only_a_dry_run(tmp_path, tiny_model, capsys):
    config = _hardware_yaml(tmp_path, tiny_model)
    assert main(["run-hw", config, "--out", str(tmp_path / "o"), "--no-prompt"]) == 2
    assert "gripper.host and arm.adapter are needed" in capsys.readouterr().err


def test_the_recommended_recipe_needs_a_view_pose_and_looks_again_from_it(
    tmp_path, tiny_model, capsys
):
    """The fallback's fresh look needs the arm out of the camera's view: without
    arm.view_pose the recipe is refused before anything is made or moved; with it, the
    fallback's cylinder baseline acts in the robot's world (its workspace), not the model's."""
    from dataclasses import replace

    import pytest

    from regrasp.errors import ConfigError
    from regrasp.evaluate.hardware import hardware_policy
    from regrasp.hw.config import load_hardware_config

    config = _hardware_yaml(tmp_path, tiny_model, workspace={"x_range_m": [-0.2, 0.2]})
    out = tmp_path / "run"
    assert main(["run-hw", config, "--out", str(out), "--dry-run", "--recipe", "recommended"]) == 2
    assert "arm.view_pose is needed" in capsys.readouterr().err and not out.exists()
    view = [0.0, -0.18, 0.38, 0.0]
    data = yaml.safe_load(open(config))
    data["arm"]["view_pose"] = view
    data["threshold"] = 1 - 1e-9  # never sure: every episode falls back
    data["max_regrasps"] = 1
    with open(config, "w") as fh:
        yaml.safe_dump(data, fh)
    cfg = load_hardware_config(config)
    outside = replace(cfg, arm=replace(cfg.arm, view_pose=(0.0, -0.3, 0.4, 0.0)))
    with pytest.raises(ConfigError, match="y = -0.3 m is outside the workspace"):
        hardware_policy(outside, "recommended")
    policy = hardware_policy(cfg, "recommended")
    assert policy.config.unsure_fallback == "cylinder" and policy.config.max_regrasps == 1
    assert policy._cylinder.sim is policy.sim and policy.sim.workspace.x_range_m == (-0.2, 0.2)
    assert main(["run-hw", config, "--out", str(out), "--dry-run", "--recipe", "recommended"]) == 0
    printed = capsys.readouterr().out
    episodes = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert all(e["refits"] == 1 for e in episodes)
    assert "arm move_to x +0.0 cm y -18.0 cm z 38.0 cm" in printed  # to the view, for the look
    saved = json.loads((out / "hardware_config.json").read_text())
    assert saved["policy_config"]["unsure_fallback"] == "cylinder"
