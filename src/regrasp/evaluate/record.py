"""A recorded episode: front camera and both GelSights side by side, as a GIF or an MP4.

A frame is taken every ``1 / fps`` seconds of simulated time (the world's frame hook), so the
video plays in real time whatever the machine's speed.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from regrasp import fileio
from regrasp.errors import ConfigError, RegraspError
from regrasp.evaluate.episode import Episode, run_episode
from regrasp.evaluate.run import episode_rng, world_for
from regrasp.sim.config import MAX_REGRASPS, SimConfig
from regrasp.sim.montage import side_by_side, state_tiles
from regrasp.sim.objects import ObjectSet
from regrasp.sim.world import World

TACTILE_VIEWS = ("difference", "raw")

FORMATS = (".gif", ".mp4")


def frame(world: World, height_px: int = 200, tactile: str = "difference") -> np.ndarray:
    """One video frame (uint8 RGB, even width and height): camera | GelSight L | GelSight R,
    with the simulated time, the finger force and the heights written under them. The
    GelSights are shown as their change from the pre-contact frame (``montage.CHANGE_LABEL``)
    or, with ``tactile="raw"``, as rendered."""
    tiles = side_by_side(state_tiles(world.observe(), tactile), height_px)
    canvas = Image.new("RGB", (tiles.width + tiles.width % 2, tiles.height + 20), (255,) * 3)
    canvas.paste(tiles, (0, 0))
    text = (
        f"t = {world.time_s:5.2f} s   force {world.force_command_n:4.1f} N   "
        f"gripper z {world.true_pose()[2] * 100:4.1f} cm   object z "
        f"{world.object_com()[2] * 100:4.1f} cm"
    )
    ImageDraw.Draw(canvas).text((4, tiles.height + 4), text, fill=(0, 0, 0))
    return np.asarray(canvas)


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> None:
    """GIF (Pillow) or MP4 (H.264 through imageio-ffmpeg's bundled ffmpeg), atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ConfigError("video", f"must end in {' or '.join(FORMATS)}, got {path}")
    if not frames:
        raise RegraspError("no frames to write")

    def write_gif(tmp: str) -> None:
        images = [
            Image.fromarray(f).quantize(colors=255, method=Image.Quantize.MEDIANCUT) for f in frames
        ]
        images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            loop=0,
            duration=round(1000 / fps),
        )

    def write_mp4(tmp: str) -> None:
        import imageio_ffmpeg

        h, w = frames[0].shape[:2]
        with warnings.catch_warnings():  # ffmpeg is forked and exec'd at once: safe
            warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called")
            writer = imageio_ffmpeg.write_frames(
                tmp,
                (w, h),
                fps=fps,
                codec="libx264",
                pix_fmt_out="yuv420p",
                quality=7,
                macro_block_size=2,
            )
            writer.send(None)
            for f in frames:
                writer.send(np.ascontiguousarray(f))
            writer.close()

    fileio.replace_atomically(path, write_gif if suffix == ".gif" else write_mp4, suffix)


def _check_video(out: Path, fps: float, tactile: str) -> Path:
    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise ConfigError("out", f"must end in {' or '.join(FORMATS)}, got {out}")
    if not math.isfinite(fps) or not 1 <= fps <= 60:
        raise ConfigError("fps", f"must be within [1, 60], got {fps}")
    if tactile not in TACTILE_VIEWS:
        raise ConfigError("tactile", f"must be one of {TACTILE_VIEWS}, got {tactile!r}")
    return out


def _filmed(world: World, out: Path, fps: float, tactile: str, run):
    """``run()`` with a frame of ``world`` every 1/fps simulated seconds, then the video at
    ``out``; (what ``run`` returned, the number of frames)."""
    frames: list[np.ndarray] = []
    world.frame_interval_s = 1.0 / fps
    world.frame_hook = lambda w: frames.append(frame(w, tactile=tactile))
    try:
        result = run()
    finally:
        world.frame_hook = None
        world.close_renderer()
    write_video(frames, out, fps)
    return result, len(frames)


def record_oracle_start(
    objects: ObjectSet,
    set_name: str,
    object_name: str,
    oracle_dir: Path,
    start: int,
    out: Path,
    fps: float = 10.0,
    tactile: str = "difference",
) -> tuple[dict, int]:
    """Start ``start`` of ``object_name`` in the oracle run ``oracle_dir`` (made with
    ``--objects set_name``), filmed in that run's world: from the learned policy's first pose
    it closes in place and lifts; back at that pose, the smallest of the regrasps the oracle
    saw hold, and its lift (``oracle.replay_start``). Its outcomes, and the frames written."""
    from regrasp.evaluate.oracle import oracle_sim, read_oracle_start, replay_start, smallest_held

    out = _check_video(out, fps, tactile)
    objects.get(object_name)
    cfg, part = read_oracle_start(oracle_dir, set_name, object_name, start)
    action = smallest_held(part)
    if action is None:
        raise RegraspError(f"{oracle_dir}: no regrasp held from start {start} of {object_name}")
    out.parent.mkdir(parents=True, exist_ok=True)
    world = World(objects, oracle_sim(cfg))
    return _filmed(
        world, out, fps, tactile, lambda: replay_start(world, object_name, start, cfg, action)
    )


def record_episode(
    objects: ObjectSet,
    object_name: str,
    policy,
    out: Path,
    seed: int = 0,
    fps: float = 10.0,
    max_regrasps: int = MAX_REGRASPS,
    tactile: str = "difference",
    sim: SimConfig | None = None,
) -> tuple[Episode, int]:
    """Run the evaluation's episode 0 of ``object_name`` (the same placement as ``evaluate``
    with this seed) with frames every 1/fps simulated seconds; write ``out``."""
    out = _check_video(out, fps, tactile)
    objects.get(object_name)
    out.parent.mkdir(parents=True, exist_ok=True)
    world = world_for(objects, policy, sim)
    rng = episode_rng(seed, object_name, 0)
    return _filmed(
        world, out, fps, tactile, lambda: run_episode(world, policy, object_name, rng, max_regrasps)
    )
