"""How far objects move where nothing should move them: after placement, on the approach to the
first grasp, and during a close at the centre of mass (the artefacts docs/sim.md lists).

    .venv/bin/python experiments/measure_artefacts.py [--objects easy hard] [--starts 5] [--json]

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


def _close_displacement(world: World, state: dict, force_n: float) -> tuple[float, float]:
    """A close with the pads centred on the object's centre of mass: how far it moved (m)
    and the largest translational kinetic energy it had during the close (J, sampled every
    10 ms of simulated time)."""
    world.reset_to(state)
    com = world.object_com()
    approach(world, [com[0], com[1], com[2], 0.0])
    before = world.object_com()
    mass, peak = world.object.mass_kg, [0.0]

    def sample(w: World) -> None:
        dof = w.model.body_dofadr[w._obj_body]
        v = w.data.qvel[dof : dof + 3]
        peak[0] = max(peak[0], 0.5 * mass * float(v @ v))

    world.frame_hook, world.frame_interval_s = sample, 0.01
    try:
        world.close(force_n)
    finally:
        world.frame_hook, world.frame_interval_s = None, 0.1
    return float(np.linalg.norm(world.object_com() - before)), peak[0]


def measure(world: World, name: str, starts: int) -> dict:
    settle, pushed, close10, close25, energy = [], [], [], [], []
    for t in range(starts):
        rng = episode_rng(0, name, t)
        settle.append(_placement(world, name, rng))
        settled = world.get_state()
        before = world.object_com()
        approach_first_grasp(world, rng)
        pushed.append(float(np.linalg.norm(world.object_com() - before)))
        for force_n, moved in ((10.0, close10), (25.0, close25)):
            dist, kinetic = _close_displacement(world, settled, force_n)
            moved.append(dist)
            energy.append(kinetic)
    cm = {
        "settle_cm": settle,
        "approach_cm": pushed,
        "close_10n_cm": close10,
        "close_25n_cm": close25,
    }
    out = {k: round(float(np.max(v)) * 100, 1) for k, v in cm.items()}
    out["close_peak_mj"] = round(float(np.max(energy)) * 1000, 2)
    return out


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
    print(
        "| set | object | settling | approach | close 10 N | close 25 N | close, peak KE (mJ) |"
        "  (largest, cm)"
    )
    print("|---|---|---|---|---|---|---|")
    for set_name, rows in results.items():
        for name, r in rows.items():
            cells = [
                r[k]
                for k in (
                    "settle_cm",
                    "approach_cm",
                    "close_10n_cm",
                    "close_25n_cm",
                    "close_peak_mj",
                )
            ]
            print(f"| {set_name} | {name} | " + " | ".join(map(str, cells)) + " |")


if __name__ == "__main__":
    main()
