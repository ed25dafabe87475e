"""`regrasp import-fos SRC --out DIR`: the public Feeling-of-Success dataset as a dataset
folder of real grasps without actions (``regrasp.collect.fos``)."""

from __future__ import annotations

from pathlib import Path

from regrasp.cli.common import add_force, claim


def add_parser(sub) -> None:
    p = sub.add_parser(
        "import-fos",
        help="convert the Feeling-of-Success .h5 files (real "
        "grasps, no action) into a dataset folder",
    )
    p.add_argument("src", type=Path, help="a calandra_corl2017_*.h5 file or their folder")
    p.add_argument("--out", type=Path, required=True, help="dataset folder to write")
    p.add_argument(
        "--bgr", action="store_true", help="the files hold OpenCV's blue-green-red channel order"
    )
    p.add_argument("--shard-trials", type=int, default=64, help="grasps per shard (64)")
    p.add_argument("--no-progress", action="store_true")
    add_force(p)
    p.set_defaults(run=run, kept="finished shards are kept; the same command resumes")


def run(args) -> int:
    from regrasp.collect.fos import import_fos, scan_sources
    from regrasp.sim.config import SimConfig

    sim = SimConfig()
    cfg = scan_sources(
        args.src,
        (sim.camera.rgb_height_px, sim.camera.rgb_width_px),
        (sim.gelsight_left.height_px, sim.gelsight_left.width_px),
        args.bgr,
        args.shard_trials,
    )
    claim(args, "collection")
    n = import_fos(args.src, args.out, cfg, progress=not args.no_progress)
    total = sum(source[2] for source in cfg.sources)
    print(
        f"imported {n} grasps ({total} in {len(cfg.sources)} files) into {args.out}; "
        f"`regrasp dataset info {args.out}` summarises them"
    )
    return 0
