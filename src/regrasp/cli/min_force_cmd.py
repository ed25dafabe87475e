"""`regrasp min-force --checkpoint C [--object green_tea_cup] --out DIR`: the paper's
minimum-force experiment (max_success vs min_force)."""

from __future__ import annotations

from pathlib import Path

from regrasp.cli.common import add_force, add_kappa, add_lift_options, claim


def add_parser(sub) -> None:
    p = sub.add_parser("min-force", help="max_success vs min_force grasps of one object")
    p.add_argument("--checkpoint", required=True, help="model folder or checkpoint.pt")
    p.add_argument("--objects", default="easy")
    p.add_argument("--object", default="green_tea_cup")
    p.add_argument("--trials", type=int, default=100, help="grasps per objective (100)")
    p.add_argument("--threshold", type=float, default=0.9)
    add_kappa(p)
    add_lift_options(p)
    p.add_argument("--touch-first", action="store_true",
                   help="never lift on the close from open fingers (not the paper's)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True)
    add_force(p)
    p.set_defaults(run=run)


def run(args) -> int:
    import json

    from regrasp import fileio
    from regrasp.evaluate.min_force import min_force_experiment
    from regrasp.policy.build import build_policy
    from regrasp.sim.objects import load_object_set

    objects = load_object_set(args.objects)
    objects.get(args.object)
    policies = {o: build_policy("learned", args.checkpoint, o, "random", args.threshold,
                                args.touch_first, kappa=args.kappa, lift_rule=args.lift_rule,
                                lift_margin=args.lift_margin,
                                stay_near_start=args.stay_near_start,
                                unsure_fallback=args.unsure_fallback)
                for o in ("max_success", "min_force")}  # fmt: skip
    claim(args, "min_force")
    min_force_experiment(objects, args.object, policies, args.out, args.trials, args.seed)
    config = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()
              if k not in ("run", "kept")}  # fmt: skip
    fileio.write_text(args.out / "config.json", json.dumps(config, indent=2))
    print((args.out / "min_force.md").read_text())
    return 0
