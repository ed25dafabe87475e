"""`regrasp recipe --out DIR [--scale full|demo]`: the project's best model, built by one
resumable command (collection, on-policy rounds, training, the privileged teacher and its
student; ``pipeline.recipe``, ``pipeline.ceiling``)."""

from __future__ import annotations

from pathlib import Path

from regrasp.cli.common import add_force, add_world, claim, world_config, write_config


def add_parser(sub) -> None:
    from regrasp.model.config import PRESETS
    from regrasp.pipeline.recipe import RECIPE_SCALES

    p = sub.add_parser("recipe", help="build the recipe's model: branched on-policy rounds")
    p.add_argument("--out", type=Path, required=True, help="run folder (resumed if present)")
    p.add_argument(
        "--scale",
        default="full",
        choices=list(RECIPE_SCALES),
        help="full: 600 + 3 x 160 states (about 70-80 min on 2 cores, then the teacher and "
        "its student); demo: 160 + 48 states, one round (about 14 min); student: 600 states, "
        "no round, the paper's network and the student on them",
    )
    p.add_argument(
        "--preset",
        default=None,
        choices=[p for p in PRESETS if p != "tiny"],
        help="every network's preset (default: the scale's, cpu); lite0: EfficientNet-Lite0's "
        'ImageNet features, fixed (docs/model.md, "Pretrained features")',
    )
    p.add_argument(
        "--evaluate",
        action="store_true",
        help="then measure the models: Table 2 on easy, hard and the rule-book objects with "
        "the paper's recipe, of the last round's model, the student, the teacher (the "
        "ceiling), a vision-only model on the same data and the cylinder on the same "
        "placements, paired, and the replays (table2.md)",
    )
    p.add_argument("--grasps", type=int, default=20, help="with --evaluate: per object (20)")
    add_world(p)
    p.add_argument("--no-progress", action="store_true")
    add_force(p)
    p.set_defaults(run=run, kept="finished stages are kept; the same command resumes")


def run(args) -> int:
    from dataclasses import asdict, replace

    from regrasp.errors import check_count
    from regrasp.pipeline.recipe import SUMMARY_FILE, TABLE2_FILE, recipe_scale, run_recipe

    scale, sim = recipe_scale(args.scale), world_config(args)
    if args.preset is not None:
        scale = replace(scale, preset=args.preset)
    grasps = check_count("grasps", args.grasps, 1, 10_000) if args.evaluate else None
    claim(args, "recipe")
    model = run_recipe(args.out, scale, sim, progress=not args.no_progress, grasps=grasps)
    write_config(args, args.out, scale=asdict(scale), open_loop=asdict(sim.open_loop))
    print((args.out / SUMMARY_FILE).read_text())
    if grasps is not None:
        print((args.out / TABLE2_FILE).read_text())
    print(f"the recipe's model: {model}")
    return 0
