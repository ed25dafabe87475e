"""How much force an object needs where the learned policy starts: close in place, lift, hold.

    python experiments/measure_force_threshold.py --objects easy --object green_tea_cup --starts 20

For starts 0..N-1 of the evaluation (``evaluate.run.episode_rng``: the placement and the
learned policy's first pose of `regrasp evaluate --seed 0`), the saved state with open
fingers is replayed once per force: close in place with that force, lift, hold 4 s. Prints
one row per start and the number held at each force (docs/model.md, "The force it is
choosing").
"""

from __future__ import annotations

import argparse

import numpy as np

from regrasp.evaluate.run import episode_rng
from regrasp.sim.config import SimConfig
from regrasp.sim.episode import approach_first_grasp, place_object, regrasp
from regrasp.sim.objects import load_object_set
from regrasp.sim.world import World

FORCES_N = (4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0)


def held_by_force(world: World, name: str, start: int, seed: int = 0) -> list[bool]:
    """Whether closing in place at each of ``FORCES_N`` holds, from start ``start``."""
    rng = episode_rng(seed, name, start)
    place_object(world, name, rng)
    approach_first_grasp(world, rng)
    s0 = world.get_state()
    held = []
    for force_n in FORCES_N:
        world.reset_to(s0)
        held.append(bool(regrasp(world, np.zeros(4), force_n, lift=True).success))
    return held


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="easy")
    parser.add_argument("--object", default="green_tea_cup")
    parser.add_argument("--starts", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    objects = load_object_set(args.objects)
    objects.get(args.object)
    world = World(objects, SimConfig())
    rows = [held_by_force(world, args.object, t, args.seed) for t in range(args.starts)]
    world.close_renderer()
    print("start  " + "  ".join(f"{f:4.0f}N" for f in FORCES_N))
    for t, row in enumerate(rows):
        print(f"{t:5d}  " + "  ".join(f"{int(h):5d}" for h in row))
    totals = np.sum(rows, axis=0)
    print("held   " + "  ".join(f"{int(k):2d}/{len(rows):<2d}" for k in totals))


if __name__ == "__main__":
    main()
