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
from regrasp.evaluate.episode import Episode, run_episode
from regrasp.sim.montage import side_by_side, tactile_difference
from regrasp.sim.objects import ObjectSet
from regrasp.sim.world import World

FORMATS = (".gif", ".mp4")


def frame(world: World, height_px: int = 200, tactile: str = "difference") -> np.ndarray:
    """One video frame (uint8 RGB, even width and height): camera | GelSight L | GelSight R,
    with the simulated time, the finger force and the heights written under them. The
    GelSights are shown as their change from the pre-contact frame (x3, as the paper's
    figures) or, with ``tactile="raw"``, as rendered."""
    obs = world.observe()
    images = [(obs["rgb"], "front camera")]
    for side in ("left", "right"):
        if tactile == "raw":
            images.append((obs[f"tactile_{side}"], f"GelSight {side}"))
        else:
            diff = tactile_difference(obs[f"tactile_{side}"], obs[f"tactile_{side}_background"])
            images.append((diff, f"GelSight {side}, change x3"))
    tiles = side_by_side(images, height_px)
    canvas = Image.new("RGB", (tiles.width + tiles.width % 2, tiles.height + 20), (255,) * 3)
    canvas.paste(tiles, (0, 0))
    text = (f"t = {world.time_s:5.2f} s   force {world.force_command_n:4.1f} N   "
            f"gripper z {world.pose()[2] * 100:4.1f} cm   object z "
            f"{world.object_com()[2] * 100:4.1f} cm")  # fmt: skip
    ImageDraw.Draw(canvas).text((4, tiles.height + 4), text, fill=(0, 0, 0))
    return np.asarray(canvas)


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> None:
    """GIF (Pillow) or MP4 (H.264 through imageio-ffmpeg's bundled ffmpeg), atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"{path}: the video must end in {' or '.join(FORMATS)}")
    if not frames:
        raise ValueError("no frames to write")

    def write_gif(tmp: str) -> None:
        images = [Image.fromarray(f).quantize(colors=255, method=Image.Quantize.MEDIANCUT)
                  for f in frames]  # fmt: skip
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], loop=0,
                       duration=round(1000 / fps))  # fmt: skip

    def write_mp4(tmp: str) -> None:
        import imageio_ffmpeg

        h, w = frames[0].shape[:2]
        with warnings.catch_warnings():  # ffmpeg is forked and exec'd at once: safe
            warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called")
            writer = imageio_ffmpeg.write_frames(tmp, (w, h), fps=fps, codec="libx264",
                                                 pix_fmt_out="yuv420p", quality=7,
                                                 macro_block_size=2)  # fmt: skip
            writer.send(None)
            for f in frames:
                writer.send(np.ascontiguousarray(f))
            writer.close()

    fileio.replace_atomically(path, write_gif if suffix == ".gif" else write_mp4, suffix)


def record_episode(objects: ObjectSet, object_name: str, policy, out: Path, seed: int = 0,
                   fps: float = 10.0, max_regrasps: int = 10,
                   tactile: str = "difference") -> tuple[Episode, int]:  # fmt: skip
    """Run one evaluation episode with frames every 1/fps simulated seconds; write ``out``."""
    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise ValueError(f"--out must end in {' or '.join(FORMATS)}, got {out}")
    if not math.isfinite(fps) or not 1 <= fps <= 60:
        raise ValueError(f"--fps must be within [1, 60], got {fps}")
    if tactile not in ("difference", "raw"):
        raise ValueError(f"--tactile must be difference or raw, got {tactile!r}")
    objects.get(object_name)
    out.parent.mkdir(parents=True, exist_ok=True)
    world = World(objects)
    frames: list[np.ndarray] = []
    world.frame_interval_s = 1.0 / fps
    world.frame_hook = lambda w: frames.append(frame(w, tactile=tactile))
    try:
        episode = run_episode(world, policy, object_name, np.random.default_rng([seed, 0, 0]),
                              max_regrasps)  # fmt: skip
    finally:
        world.frame_hook = None
        world.close_renderer()
    write_video(frames, out, fps)
    return episode, len(frames)
