"""Measure the simulated gel: press depth and contact area against force, per object.

.venv/bin/python experiments/measure_gel.py     # prints the Markdown table in docs/sim.md
"""

from __future__ import annotations

import regrasp  # noqa: F401  (MUJOCO_GL)
from regrasp.sim.config import TAXIM_FOV_H_MM, TAXIM_FOV_W_MM
from regrasp.sim.gelsight import contact_mask, gap_mm, press_depth_mm
from regrasp.sim.objects import load_object_set
from regrasp.sim.world import World

OBJECTS = ("green_tea_cup", "spice_jar", "toy_ball", "snack_box", "sponge")
FORCES_N = (4.0, 10.0, 25.0)


def main() -> None:
    world = World(load_object_set("easy"))
    cfg = world.config.gelsight_left
    print("| object | shape, softness | " + " | ".join(f"{f:g} N" for f in FORCES_N) + " |")
    print("|---|---|" + "---|" * len(FORCES_N))
    for name in OBJECTS:
        cells = []
        for force in FORCES_N:
            world.reset(name)
            p = world.object_position()
            world.move_to([p[0], p[1], p[2], 0.0])
            grip = world.close(force)
            depth = world.tactile_depth("left")
            soft = world.object.softness
            d_mm = press_depth_mm(cfg, gap_mm(cfg, depth), grip.force_left_n, soft)
            frac = contact_mask(cfg, depth, grip.force_left_n, soft).mean()
            cells.append(f"{d_mm:.2f} mm, {frac * TAXIM_FOV_W_MM * TAXIM_FOV_H_MM:.0f} mm²")
        o = world.object
        print(f"| {name} | {o.shape}, {o.softness:g} | " + " | ".join(cells) + " |")
    print(f"\n(contact area within the imaged {TAXIM_FOV_W_MM:.1f} x {TAXIM_FOV_H_MM:.1f} mm)")


if __name__ == "__main__":
    main()
