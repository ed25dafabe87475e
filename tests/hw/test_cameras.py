"""Camera readers against recorded frames; the depth camera's geometry against a scene whose
depth was ray-cast exactly."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from scene import BOX_CENTRE, BOX_HEIGHT, INTRINSICS, camera_to_table, depth_image_m, gel_frame

from regrasp.hw.cameras import DepthCamera, GelSightReader, RecordedFrames, SensorError
from regrasp.images import fit_image
from regrasp.sim.cylinder import fitted_cylinder


def _record(folder, frames):
    folder.mkdir()
    for i, f in enumerate(frames):
        if f.dtype == np.uint8 and f.ndim == 3:
            Image.fromarray(f).save(folder / f"{i:03d}.png")
        else:
            np.save(folder / f"{i:03d}.npy", f)
    return RecordedFrames(folder)


def test_gelsight_frames_are_cropped_sized_and_backgrounded(tmp_path):
    frames = [gel_frame(False), gel_frame(True)]
    reader = GelSightReader(_record(tmp_path / "gel", frames), (30, 40), crop=(2, 4, 6, 10))
    background = reader.capture_background()
    assert np.array_equal(background, fit_image(frames[0][2:-4, 6:-10], 30, 40))
    touching = reader.read()
    assert touching.shape == (30, 40, 3) and touching.astype(int).sum() > background.sum()
    assert np.array_equal(reader.pre_contact(), background)
    assert np.array_equal(reader.read(), background)  # the recording starts again


def test_recordings_that_are_not_refused(tmp_path):
    with pytest.raises(SensorError, match="no such folder"):
        RecordedFrames(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SensorError, match="no frames"):
        RecordedFrames(tmp_path / "empty")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "0.png").write_text("no image")
    with pytest.raises(SensorError, match="not a readable frame"):
        RecordedFrames(tmp_path / "bad").read()
    reader = GelSightReader(_record(tmp_path / "depth", [np.zeros((4, 4), np.uint16)]), (3, 4))
    with pytest.raises(Exception, match="expected a uint8 colour image"):
        reader.read()


def test_depth_points_land_in_the_table_frame(tmp_path):
    pose = camera_to_table()
    depth_mm = np.round(depth_image_m(pose) * 1000).astype(np.uint16)
    color = np.full((96, 128, 3), 80, np.uint8)
    cam = DepthCamera(
        _record(tmp_path / "c", [color]),
        _record(tmp_path / "d", [depth_mm]),
        INTRINSICS,
        pose,
        (64, 64),
    )
    pts = cam.points()
    on_table = np.abs(pts[:, 2]) < 0.004
    on_box = np.abs(pts[:, 2] - BOX_HEIGHT) < 0.004
    assert on_table.mean() > 0.5 and on_box.sum() > 50
    assert np.all(np.abs(pts[on_box, :2] - BOX_CENTRE) <= 0.031)  # the top face, within 1 mm
    assert np.allclose(cam.position(), pose[:3, 3]) and cam.rgb().shape == (64, 64, 3)
    cyl = fitted_cylinder(pts, cam.position(), np.random.default_rng(0))
    assert cyl is not None
    assert np.hypot(cyl.centre_x_m - BOX_CENTRE[0], cyl.centre_y_m - BOX_CENTRE[1]) < 0.015
    assert abs(cyl.height_m - BOX_HEIGHT) < 0.005


def test_a_camera_through_opencv_gives_rgb_frames(tmp_path):
    """A video file stands for the UVC device (OpenCV opens both by path): red, green and
    blue frames come out in RGB order, after the stale frames are dropped."""
    import cv2

    from regrasp.hw.cameras import OpenCVCamera

    path = str(tmp_path / "gel.avi")
    writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 10, (64, 48))
    for bgr in ((0, 0, 255), (0, 255, 0), (255, 0, 0)) * 2:
        writer.write(np.full((48, 64, 3), bgr, np.uint8))
    writer.release()
    camera = OpenCVCamera(path, flush_frames=0)
    colours = [camera.read()[24, 32].astype(int) for _ in range(3)]
    for got, want in zip(colours, ((255, 0, 0), (0, 255, 0), (0, 0, 255)), strict=True):
        assert np.abs(got - want).max() <= 8  # JPEG
    camera.flush_frames = 1  # drops the red frame, reads the green one
    assert np.abs(camera.read()[24, 32].astype(int) - (0, 255, 0)).max() <= 8
    camera.close()
    with pytest.raises(SensorError, match="cannot be opened"):
        OpenCVCamera(str(tmp_path / "missing.avi"))
