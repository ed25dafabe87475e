"""`regrasp record --object NAME --policy P --out FILE.gif|mp4`: one episode as a video."""

from __future__ import annotations

from pathlib import Path

from regrasp.evaluate.run import POLICIES


def add_parser(sub) -> None:
    p = sub.add_parser("record", help="record one grasp episode as a GIF or MP4")
    p.add_argument("--objects", default="easy", help="built-in set or object YAML (easy)")
    p.add_argument("--object", default="green_tea_cup", help="object name (green_tea_cup)")
    p.add_argument("--policy", default="cylinder", choices=POLICIES)
    p.add_argument("--checkpoint", default=None, help="model folder or checkpoint.pt")
    p.add_argument("--objective", default="max_success", choices=["max_success", "min_force",
                                                                  "tradeoff"])  # fmt: skip
    p.add_argument("--search", default="random", choices=["random", "cem"])
    p.add_argument("--threshold", type=float, default=0.9)
    p.add_argument("--max-regrasps", type=int, default=10)
    p.add_argument("--fps", type=float, default=10.0, help="frames per simulated second (10)")
    p.add_argument(
        "--tactile",
        default="difference",
        choices=["difference", "raw"],
        help="GelSight frames as their change from contact-free (default) or raw",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="FILE.gif or FILE.mp4")
    p.set_defaults(run=run)


def run(args) -> int:
    from regrasp.evaluate.record import FORMATS, record_episode
    from regrasp.evaluate.run import build_policy
    from regrasp.sim.objects import load_object_set

    if args.out.suffix.lower() not in FORMATS:
        raise ValueError(f"--out must end in {' or '.join(FORMATS)}, got {args.out}")
    objects = load_object_set(args.objects)
    objects.get(args.object)
    policy = build_policy(args.policy, args.checkpoint, args.objective, args.search,
                          args.threshold)  # fmt: skip
    episode, n = record_episode(objects, args.object, policy, args.out, args.seed, args.fps,
                                args.max_regrasps, args.tactile)  # fmt: skip
    outcome = "held" if episode.success else "dropped"
    print(
        f"{policy.name} on {args.object}: {outcome} after {episode.regrasps} regrasp(s) at "
        f"{episode.force_n:.1f} N; wrote {args.out} ({n} frames, {n / args.fps:.1f} s)"
    )
    return 0
