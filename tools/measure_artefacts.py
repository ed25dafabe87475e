"""How far objects move where nothing should move them: after placement, on the approach to the
first grasp, and during a close at the centre of mass (the world issue's artefacts).

    .venv/bin/python tools/measure_artefacts.py [--objects easy hard] [--starts 5] [--json]

Per object, over the evaluation's starts (``episode_rng(0, name, t)``): how far the object's
centre of mass ended from where it was put down (settling: a tall ellipsoid tips and rolls),
how far the open gripper's approach to the learned policy's first pose pushed it, and the
largest displacement of a close at 10 N and 25 N with the pads centred on the settled object
at its centre-of-mass height (a compliant contact that ejects moves it by decimetres).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import regrasp  # noqa: F401  (MUJOCO_GL)
from regrasp.evaluate.run import episode_rng
from regrasp.sim.episode import approach, approach_first_grasp, place_object
from regrasp.sim.objects import load_object_set
from regrasp.sim.world import World


def _placement(world: World, name: str, rng: np.random.Generator) -> float:
    """Place as the evaluation does; the settled object's horizontal distance (m) from where
    it was put down."""
    place_object(world, name, rng)
    x, y, _ = world.get_state()["object_pose"]
    return float(np.hypot(*(world.object_position()[:2] - (x, y))))


def _close_displacement(world: World, state: dict, force_n: float) -> float:
    """A close with the pads centred on the object's centre of mass: how far it moved (m)."""
    world.reset_to(state)
    com = world.object_com()
    approach(world, [com[0], com[1], com[2], 0.0])
    before = world.object_com()
    world.close(force_n)
    return float(np.linalg.norm(world.object_com() - before))


def measure(world: World, name: str, starts: int) -> dict:
    settle, pushed, close10, close25 = [], [], [], []
    for t in range(starts):
        rng = episode_rng(0, name, t)
        settle.append(_placement(world, name, rng))
        settled = world.get_state()
        before = world.object_com()
        approach_first_grasp(world, rng)
        pushed.append(float(np.linalg.norm(world.object_com() - before)))
        close10.append(_close_displacement(world, settled, 10.0))
        close25.append(_close_displacement(world, settled, 25.0))
    cm = {"settle_cm": settle, "approach_cm": pushed, "close_10n_cm": close10,
          "close_25n_cm": close25}  # fmt: skip
    return {k: round(float(np.max(v)) * 100, 1) for k, v in cm.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--objects", nargs="+", default=["easy", "hard"])
    p.add_argument("--starts", type=int, default=5)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    results = {}
    for set_name in args.objects:
        objects = load_object_set(set_name)
        world = World(objects)
        results[set_name] = {n: measure(world, n, args.starts) for n in objects.names()}
        world.close_renderer()
    if args.json:
        print(json.dumps(results, indent=2))
        return
    print("| set | object | settling | approach | close 10 N | close 25 N |  (largest, cm)")
    print("|---|---|---|---|---|---|")
    for set_name, rows in results.items():
        for name, r in rows.items():
            print(f"| {set_name} | {name} | {r['settle_cm']} | {r['approach_cm']} | "
                  f"{r['close_10n_cm']} | {r['close_25n_cm']} |")  # fmt: skip


if __name__ == "__main__":
    main()
