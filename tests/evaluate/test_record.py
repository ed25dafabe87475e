"""Recorded episodes: frames on simulated time, GIF and MP4 files, clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from regrasp.cli.main import main
from regrasp.evaluate.record import record_episode, write_video
from regrasp.policy.baselines import CylinderPolicy

TEST_OBJECTS = str(Path(__file__).parents[1] / "fixtures" / "test_objects.yaml")


def test_gif_has_one_frame_per_simulated_interval(test_objects, tmp_path):
    out = tmp_path / "cup.gif"
    episode, n = record_episode(test_objects, "cup", CylinderPolicy(), out, seed=1, fps=4)
    with Image.open(out) as gif:
        assert gif.n_frames == n
        assert gif.info["duration"] == 250
        w, h = gif.size
    assert w % 2 == 0 and h % 2 == 0 and w > 2 * h  # camera and two GelSights side by side
    assert episode.object_name == "cup" and episode.actions  # the cylinder grasp was recorded
    # an episode is seconds of simulated time: the frame count follows it, not the machine
    assert 4 * 5 <= n <= 4 * 30


def test_mp4_is_h264(tmp_path):
    frames = [np.full((20, 30, 3), i * 20, np.uint8) for i in range(6)]
    out = tmp_path / "v.mp4"
    write_video(frames, out, fps=5)
    head = out.read_bytes()[:64]
    assert b"ftyp" in head and out.stat().st_size > 200
    assert not list(tmp_path.glob(".v*"))  # no temporary file left


def test_bad_record_input_writes_nothing(tmp_path, capsys):
    assert (
        main(
            [
                "record",
                "--objects",
                TEST_OBJECTS,
                "--object",
                "cup",
                "--out",
                str(tmp_path / "x.avi"),
            ]
        )
        == 2
    )
    assert "must end in .gif or .mp4" in capsys.readouterr().err
    assert (
        main(
            [
                "record",
                "--objects",
                TEST_OBJECTS,
                "--object",
                "teapot",
                "--out",
                str(tmp_path / "x.gif"),
            ]
        )
        == 2
    )
    assert "no object named 'teapot'" in capsys.readouterr().err
    assert (
        main(
            [
                "record",
                "--objects",
                TEST_OBJECTS,
                "--object",
                "cup",
                "--policy",
                "learned",
                "--checkpoint",
                str(tmp_path / "none"),
                "--out",
                str(tmp_path / "x.gif"),
            ]
        )
        == 2
    )
    assert "no such checkpoint" in capsys.readouterr().err
    with pytest.raises(ValueError, match="no frames"):
        write_video([], tmp_path / "y.gif", 10)
    assert list(tmp_path.iterdir()) == []
