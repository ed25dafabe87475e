"""`regrasp objects list SET_OR_FILE`: one line per object, or the validation error."""

from __future__ import annotations

from regrasp.sim.objects import load_object_set


def add_parser(sub) -> None:
    p = sub.add_parser("objects", help="inspect object sets")
    osub = p.add_subparsers(dest="objects_command", required=True)
    lp = osub.add_parser("list", help="list the objects of a built-in set or a YAML file")
    lp.add_argument("set_or_file", help="built-in set (train, easy, hard) or a YAML path")
    lp.set_defaults(run=run_list)


def run_list(args) -> int:
    objects = load_object_set(args.set_or_file)
    print(f"{'name':<20} {'shape':<10} {'mass_g':>8} {'friction':>9} {'softness':>9}")
    for o in objects.objects:
        print(
            f"{o.name:<20} {o.shape:<10} {o.mass_kg * 1000:8.1f} {o.friction:9.3f} "
            f"{o.softness:9.3f}"
        )
    print(f"# {len(objects)} objects from {objects.source}")
    return 0
