"""Cylinder-fit accuracy against the simulator's object poses, for each built-in set.

.venv/bin/python tools/measure_cylinder_fit.py      # the figures in docs/dataset.md
"""

from __future__ import annotations

import numpy as np

import regrasp  # noqa: F401  (MUJOCO_GL)
from regrasp.sim.cylinder import fit_cylinder
from regrasp.sim.objects import load_object_set
from regrasp.sim.world import World


def main() -> None:
    for name in ("train", "easy", "hard"):
        objects = load_object_set(name)
        world = World(objects)
        rng = np.random.default_rng(0)
        plain, corrected, height = [], [], []
        for obj in objects.objects:
            x, y = rng.uniform(-0.1, 0.1, 2)
            world.reset(obj.name, (x, y, rng.uniform(-np.pi, np.pi)))
            if not world.object_in_workspace():
                continue
            p = world.object_position()
            cloud, cam = world.scene_point_cloud(), world.front_camera_pose()[0]
            c0 = fit_cylinder(cloud, np.random.default_rng(1))
            c1 = fit_cylinder(cloud, np.random.default_rng(1), cam)
            plain.append(np.hypot(c0.centre_x_m - p[0], c0.centre_y_m - p[1]))
            corrected.append(np.hypot(c1.centre_x_m - p[0], c1.centre_y_m - p[1]))
            if world.object_tilt_rad() < 0.05:
                height.append(abs(c1.height_m - (p[2] + obj.half_extents_m()[2])))
        mm = 1000
        print(
            f"{name}: {len(corrected)} objects; centre error median {np.median(corrected) * mm:.1f}"
            f" mm, p90 {np.percentile(corrected, 90) * mm:.1f} mm (plain median: "
            f"{np.median(plain) * mm:.1f} mm); height error p90 "
            f"{np.percentile(height, 90) * mm:.2f} mm over {len(height)} upright objects"
        )


if __name__ == "__main__":
    main()
