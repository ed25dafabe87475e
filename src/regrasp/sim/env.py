"""Gymnasium environment: one regrasp per step, as in the paper.

An episode starts with the open gripper at a pose near the object (fingers not closed). Each
action (dx, dy, dz [m], dyaw [rad], force [N], lift [0/1]) opens the fingers, moves by the
motion, closes with the force and, when ``lift > 0.5``, lifts and holds for 4 s: the episode
then terminates with reward 1 on success, 0 on failure. Steps without a lift give reward 0.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from regrasp.sim.config import SimConfig
from regrasp.sim.objects import ObjectSet, load_object_set
from regrasp.sim.scene import DEPTH_FAR_M
from regrasp.sim.world import World

OBS_RGB = "rgb"
OBS_DEPTH = "depth"
OBS_TACTILE_LEFT = "tactile_left"
OBS_TACTILE_RIGHT = "tactile_right"
OBS_TACTILE_LEFT_BG = "tactile_left_background"
OBS_TACTILE_RIGHT_BG = "tactile_right_background"
OBS_POSE = "pose"
OBS_FORCE = "force"
OBS_KEYS = (
    OBS_RGB,
    OBS_DEPTH,
    OBS_TACTILE_LEFT,
    OBS_TACTILE_RIGHT,
    OBS_TACTILE_LEFT_BG,
    OBS_TACTILE_RIGHT_BG,
    OBS_POSE,
    OBS_FORCE,
)

# The paper's regrasp ranges: translation [-2, +2] cm per axis, rotation [-17, +17] degrees.
MAX_TRANSLATION_M = 0.02
MAX_ROTATION_RAD = math.radians(17.0)


class RegraspEnv(gym.Env):
    """See the module docstring. ``reset(options=...)`` accepts ``object`` (name),
    ``object_pose`` (x, y, yaw) and ``gripper_pose`` (x, y, z, yaw)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        objects: str | ObjectSet = "train",
        config: SimConfig | None = None,
        max_regrasps: int = 10,
        render_mode: str | None = None,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.object_set = load_object_set(objects) if isinstance(objects, str) else objects
        self.world = World(self.object_set, config)
        cfg = self.world.config
        self.render_mode = render_mode
        self.max_regrasps = int(max_regrasps)
        g = cfg.gripper
        self.action_space = spaces.Box(
            low=np.array(
                [-MAX_TRANSLATION_M] * 3 + [-MAX_ROTATION_RAD, g.min_force_n, 0.0], dtype=np.float32
            ),
            high=np.array(
                [MAX_TRANSLATION_M] * 3 + [MAX_ROTATION_RAD, g.max_force_n, 1.0], dtype=np.float32
            ),
        )
        self.observation_space = self._observation_space(cfg)
        self._steps = 0
        self._done = True

    @staticmethod
    def _observation_space(cfg: SimConfig) -> spaces.Dict:
        cam, ws = cfg.camera, cfg.workspace

        def image(h: int, w: int) -> spaces.Box:
            return spaces.Box(0, 255, (h, w, 3), np.uint8)

        tl = image(cfg.gelsight_left.height_px, cfg.gelsight_left.width_px)
        tr = image(cfg.gelsight_right.height_px, cfg.gelsight_right.width_px)
        lo = np.array([ws.x_range_m[0], ws.y_range_m[0], ws.z_range_m[0], -2 * math.pi])
        hi = np.array([ws.x_range_m[1], ws.y_range_m[1], ws.z_range_m[1], 2 * math.pi])
        return spaces.Dict(
            {
                OBS_RGB: image(cam.rgb_height_px, cam.rgb_width_px),
                OBS_DEPTH: spaces.Box(
                    0.0, DEPTH_FAR_M, (cam.depth_height_px, cam.depth_width_px), np.float32
                ),  # background reads as the far plane
                OBS_TACTILE_LEFT: tl,
                OBS_TACTILE_RIGHT: tr,
                OBS_TACTILE_LEFT_BG: tl,
                OBS_TACTILE_RIGHT_BG: tr,
                # Measured pose may overshoot the commanded workspace by servo error: pad by 1 cm.
                OBS_POSE: spaces.Box(lo - 0.01, hi + 0.01, (4,), np.float64),
                OBS_FORCE: spaces.Box(0.0, cfg.gripper.max_force_n, (1,), np.float32),
            }
        )

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"object", "object_pose", "gripper_pose"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}")
        rng = self.np_random
        name = options.get("object")
        if name is None:
            name = self.object_set.names()[int(rng.integers(len(self.object_set)))]
        lo, hi = self.world.config.workspace.object_xy_range_m
        pose = options.get("object_pose")
        if pose is None:
            pose = (rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi))
        self.world.reset(name, tuple(pose))
        gripper = options.get("gripper_pose")
        if gripper is None:
            gripper = self._default_gripper_pose(rng)
        self.world.move_to(gripper)
        self._steps, self._done = 0, False
        return self.world.observe(), self._info()

    def _default_gripper_pose(self, rng: np.random.Generator) -> np.ndarray:
        """Open fingers around the object's true centre, a height drawn as the paper's data
        collection does, z in [max(1 cm, h - finger length), h - 1.5 cm], and a random yaw."""
        w = self.world
        p = w.object_position()
        top = float(p[2] + w.object.half_extents_m()[2])
        z_min = w.config.workspace.z_range_m[0]
        lo = max(z_min, top - w.config.gripper.finger_length_m)
        hi = max(lo, top - 0.015)
        return np.array([p[0], p[1], rng.uniform(lo, hi), rng.uniform(-math.pi / 2, math.pi / 2)])

    def step(self, action):
        if self._done:
            raise RuntimeError("episode is over: call reset() first")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (6,):
            raise ValueError(f"action is (dx, dy, dz, dyaw, force_n, lift), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        low, high = (
            self.action_space.low.astype(np.float64),
            self.action_space.high.astype(np.float64),
        )
        bad = np.nonzero((a < low - 1e-6) | (a > high + 1e-6))[0]
        if bad.size:
            names = ["dx_m", "dy_m", "dz_m", "dyaw_rad", "force_n", "lift"]
            i = int(bad[0])
            raise ValueError(
                f"action {names[i]} = {a[i]:.4g} is outside [{low[i]:.4g}, {high[i]:.4g}]"
            )
        w = self.world
        w.check_pose(
            w.commanded_pose() + a[:4]
        )  # before anything moves: a bad command changes nothing
        w.open()
        w.move_relative(*a[:4])
        w.close(a[4])
        self._steps += 1
        reward, terminated = 0.0, False
        info_extra: dict[str, Any] = {}
        if a[5] > 0.5:
            success = w.lift_and_hold()
            reward, terminated = float(success), True
            info_extra["success"] = success
        truncated = not terminated and self._steps >= self.max_regrasps
        self._done = terminated or truncated
        return w.observe(), reward, terminated, truncated, {**self._info(), **info_extra}

    def _info(self) -> dict[str, Any]:
        grip = self.world.grip()
        return {
            "object": self.world.object.name,
            "object_position_m": self.world.object_position(),
            "pad_force_n": np.array([grip.force_left_n, grip.force_right_n]),
            "regrasps": self._steps,
        }

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from regrasp.sim.montage import montage

        obs = self.world.observe()
        return montage(obs)

    def close(self):
        self.world.close_renderer()
