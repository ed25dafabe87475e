"""The cylinder fit's error with the exact depth render and with the Kinect v2 model.

For the evaluation's first placements of each object: the fitted centre's horizontal distance
from the object's true centre (its bounding-box centre on the table) and the fitted height's
error against the true top. ``.venv/bin/python experiments/measure_cylinder_fit.py [--objects
easy hard] [--starts 5]``; prints a markdown table (median and largest, mm; misses).
"""

from __future__ import annotations

import argparse

import numpy as np

import regrasp  # noqa: F401  (MUJOCO_GL)
from regrasp.evaluate.run import episode_rng
from regrasp.sim.cylinder import fitted_cylinder
from regrasp.sim.episode import place_object
from regrasp.sim.objects import load_object_set
from regrasp.sim.resting import resting_extent_m
from regrasp.sim.world import World


def fit_errors_mm(world: World, name: str, starts: int) -> dict[str, list[float]]:
    """Per placement: (centre error, height error) in mm for the exact and the Kinect depth;
    NaN where the fit found nothing."""
    out: dict[str, list[float]] = {"exact_xy": [], "kinect_xy": [], "exact_h": [], "kinect_h": []}
    top = resting_extent_m(world.objects.get(name))[1]
    for t in range(starts):
        rng = episode_rng(0, name, t)
        place_object(world, name, rng)
        truth = world.object_position()[:2]
        pos = world.front_camera_pose()[0]
        for kind, exact in (("exact", True), ("kinect", False)):
            cloud = world.scene_point_cloud(exact=exact)
            cyl = fitted_cylinder(cloud, pos, np.random.default_rng(t))
            if cyl is None:
                out[f"{kind}_xy"].append(float("nan"))
                out[f"{kind}_h"].append(float("nan"))
                continue
            err = np.hypot(cyl.centre_x_m - truth[0], cyl.centre_y_m - truth[1])
            out[f"{kind}_xy"].append(float(err) * 1000)
            out[f"{kind}_h"].append(float(cyl.height_m - top) * 1000)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--objects", nargs="+", default=["easy", "hard"])
    p.add_argument("--starts", type=int, default=5)
    args = p.parse_args()
    print(
        "| set | object | material | centre error exact / Kinect (median, max mm) | "
        "height error exact / Kinect (median mm) | no fit (Kinect) |"
    )
    print("|---|---|---|---|---|---|")
    pooled: dict[str, list[float]] = {}
    for set_name in args.objects:
        objects = load_object_set(set_name)
        world = World(objects)
        for name in objects.names():
            e = fit_errors_mm(world, name, args.starts)
            for k, v in e.items():
                pooled.setdefault(k, []).extend(v)

            def med(k: str, fn=np.nanmedian, e=e) -> str:
                v = np.asarray(e[k])
                return "-" if np.all(np.isnan(v)) else f"{fn(v):.1f}"

            misses = int(np.isnan(e["kinect_xy"]).sum())
            print(
                f"| {set_name} | {name} | {objects.get(name).material} | "
                f"{med('exact_xy')}, {med('exact_xy', np.nanmax)} / {med('kinect_xy')}, "
                f"{med('kinect_xy', np.nanmax)} | {med('exact_h')} / {med('kinect_h')} | "
                f"{misses}/{args.starts} |"
            )
        world.close_renderer()
    for kind in ("exact", "kinect"):
        xy = np.asarray(pooled[f"{kind}_xy"])
        print(
            f"all, {kind}: centre error median {np.nanmedian(xy):.1f} mm, 90th percentile "
            f"{np.nanpercentile(xy, 90):.1f} mm, max {np.nanmax(xy):.1f} mm, "
            f"no fit {int(np.isnan(xy).sum())}/{len(xy)}"
        )


if __name__ == "__main__":
    main()
