"""`regrasp crossval DATA --folds 3 --preset P --out DIR`: the paper's Table 1."""

from __future__ import annotations

from pathlib import Path

from regrasp.cli.common import add_force, add_training_options, claim
from regrasp.errors import ConfigError
from regrasp.model.config import PRESETS, VARIANTS


def add_parser(sub) -> None:
    p = sub.add_parser("crossval", help="K-fold cross-validation by object (Table 1)")
    p.add_argument("data", type=Path, nargs="+", help="dataset folder(s)")
    p.add_argument("--folds", type=int, default=3)
    p.add_argument("--preset", default="cpu", choices=list(PRESETS))
    p.add_argument("--out", type=Path, required=True)
    p.add_argument(
        "--variants",
        nargs="+",
        default=None,
        choices=list(VARIANTS),
        help="default: vision tactile tactile_vision tactile_vision_no_action; on imported "
        "real grasps (no actions): vision_no_action tactile_no_action tactile_vision_no_action",
    )
    p.add_argument("--iterations", type=int, default=None, help="per run; default: preset's")
    p.add_argument("--seed", type=int, default=None)
    add_training_options(p)
    p.add_argument("--no-progress", action="store_true")
    add_force(p)
    p.set_defaults(
        run=run, kept="finished runs and the last checkpoint are kept; the same command resumes"
    )


def run(args) -> int:
    from regrasp.train.config import train_config
    from regrasp.train.crossval import crossval

    if args.folds < 2:
        raise ConfigError("folds", f"must be at least 2, got {args.folds}")
    cfg = train_config(
        args.preset,
        args.iterations,
        args.seed,
        args.workers,
        precision=args.precision,
        threads=args.threads,
        rank_weight=args.rank_weight,
        rank_group=args.rank_group,
        hue_augment=args.hue_augment,
        fusion_layers=args.fusion_layers,
        pool=args.pool,
        half_turn=args.half_turn,
    )
    variants = tuple(args.variants) if args.variants else None
    claim(args, "crossval")
    crossval(
        args.data, args.out, args.preset, cfg, args.folds, variants, progress=not args.no_progress
    )
    print((args.out / "table1.md").read_text())
    print(f"wrote {args.out}/table1.md, table1.csv, crossval.json")
    return 0
