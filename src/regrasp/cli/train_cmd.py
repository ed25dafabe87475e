"""`regrasp train DATA --variant V --preset P --out DIR`: one model, calibrated."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from regrasp.cli.common import add_force, add_training_options, claim
from regrasp.errors import ConfigError, check_count
from regrasp.model.config import PRESETS, VARIANTS
from regrasp.model.teacher import VARIANT as TEACHER
from regrasp.train.config import ENSEMBLE_SAMPLES

MAX_MEMBERS = 64  # an ensemble's members, all in one checkpoint and scored together

PRESET_HELP = (
    "paper: three ResNet-50s (a GPU); cpu: a small CNN from scratch (two cores); lite0: "
    "EfficientNet-Lite0's ImageNet features, shipped with its package, fixed; lite0_tuned: "
    "the same, fine-tuned; tiny: tests"
)


def add_parser(sub) -> None:
    p = sub.add_parser("train", help="train the visuo-tactile outcome model")
    p.add_argument(
        "data",
        type=Path,
        nargs="+",
        help="dataset folder(s) from `regrasp collect` (several: trained on all)",
    )
    help_ = f"the network's inputs; {TEACHER}: the teacher, trees on the simulator's state"
    p.add_argument("--variant", default="tactile_vision", choices=[*VARIANTS, TEACHER], help=help_)
    p.add_argument("--preset", default="cpu", choices=list(PRESETS), help=PRESET_HELP)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--iterations", type=int, default=None, help="default: the preset's")
    p.add_argument("--folds", type=int, default=None, help="K-fold split by object ...")
    p.add_argument("--fold", type=int, default=None, help="... holding out fold I")
    p.add_argument("--pretrained", default=None, help="torchvision ResNet state dict (.pth)")
    p.add_argument("--resume", action="store_true", help="continue DIR/checkpoint.pt")
    p.add_argument(
        "--stop-after",
        type=int,
        default=None,
        help="checkpoint and stop at this iteration (continue with --resume)",
    )
    p.add_argument("--seed", type=int, default=None)
    p.add_argument(
        "--ensemble",
        type=int,
        default=None,
        help="K members, each on a bootstrap of the training objects, in one "
        "checkpoint (resumes finished members)",
    )
    p.add_argument(
        "--ensemble-sample",
        default=None,
        choices=list(ENSEMBLE_SAMPLES),
        help="bootstrap (the default): each member on a bootstrap of the training objects; "
        "all: each on all of them from its own initialisation, member 0 the single model; "
        "seeds: as all, each with its own batch order and crops too",
    )
    p.add_argument(
        "--first-member",
        type=Path,
        default=None,
        help="with --ensemble-sample all or seeds: member 0 is this finished model (of the same "
        "data, split and schedule), copied instead of trained again",
    )
    add_training_options(p)
    _add_teacher_options(p)
    p.add_argument(
        "--cache-mib",
        type=int,
        default=None,
        help="keep decoded examples in memory up to this size (0: never; default: the preset's)",
    )
    p.add_argument("--no-progress", action="store_true")
    add_force(p)
    p.set_defaults(run=run, kept="the last checkpoint is kept; continue with --resume")


def _add_teacher_options(p) -> None:
    """--teacher, --teacher-actions, --teacher-weight: a student's teacher."""
    p.add_argument(
        "--teacher",
        type=Path,
        default=None,
        help=f"train a student: a {TEACHER} teacher's checkpoint, whose scores of many "
        "actions per stored state (drawn as the planner draws them) are soft targets "
        "beside the labels (schema-5 data)",
    )
    p.add_argument(
        "--teacher-actions", type=int, default=None, help="with --teacher: actions per state (32)"
    )
    p.add_argument(
        "--teacher-weight",
        type=float,
        default=None,
        help="with --teacher: the teacher term's weight in the loss (3.0)",
    )


def run(args) -> int:

    from regrasp.train.config import train_config
    from regrasp.train.loop import train

    cfg = train_config(
        args.preset,
        args.iterations,
        args.seed,
        args.workers,
        args.cache_mib,
        args.precision,
        args.threads,
        args.rank_weight,
        args.rank_group,
        args.hue_augment,
        args.fusion_layers,
        args.pool,
        args.half_turn,
    )
    if (args.folds is None) != (args.fold is None):
        raise ConfigError("folds", "and --fold go together")
    if args.variant == TEACHER:
        return _run_teacher(args)
    cfg = _with_teacher(args, cfg)
    if args.ensemble is not None:
        return _run_ensemble(args, cfg)
    if args.ensemble_sample is not None or args.first_member is not None:
        what = "ensemble_sample" if args.first_member is None else "first_member"
        raise ConfigError(what, "needs --ensemble K")
    claim(args, "training")
    m = train(
        args.data,
        args.out,
        args.variant,
        args.preset,
        cfg,
        args.folds,
        args.fold,
        args.pretrained,
        args.resume,
        progress=not args.no_progress,
        stop_after=args.stop_after,
    )
    if not m:
        print(f"stopped at iteration {args.stop_after}; continue with --resume")
    else:
        print(
            f"{args.variant} ({args.preset}): validation accuracy {m['val_accuracy']:.1%} "
            f"(chance {m['chance']:.1%}), AUC {m['val_auc']:.3f}, ECE {m['ece_before']:.3f} "
            f"-> {m['ece_after']:.3f} after Platt scaling; {m['examples_per_s']:.0f} "
            f"examples/s; wrote {args.out}/checkpoint.pt, metrics.json"
        )
    return 0


def _run_ensemble(args, cfg) -> int:
    from regrasp.train.ensemble import train_ensemble

    check_count("ensemble", args.ensemble, 2, MAX_MEMBERS)
    if args.pretrained or args.stop_after is not None:
        raise ConfigError(
            "ensemble", "trains and resumes its members itself: no --pretrained or --stop-after"
        )
    claim(args, "training")
    m = train_ensemble(
        args.data,
        args.out,
        args.variant,
        args.preset,
        replace(cfg, ensemble_sample=args.ensemble_sample or cfg.ensemble_sample),
        args.ensemble,
        args.folds,
        args.fold,
        progress=not args.no_progress,
        first_member=args.first_member,
    )
    print(
        f"{args.variant} ensemble of {args.ensemble} ({args.preset}): validation accuracy "
        f"{m['val_accuracy']:.1%} (chance {m['chance']:.1%}), AUC {m['val_auc']:.3f}, ECE "
        f"{m['ece_after']:.3f}, members' spread {m['member_spread_mean']:.3f}; wrote "
        f"{args.out}/checkpoint.pt, metrics.json"
    )
    return 0


def _run_teacher(args) -> int:
    from regrasp.train.teacher import train_teacher

    for name in ("ensemble", "pretrained", "stop_after"):
        if getattr(args, name) not in (None, False):
            raise ConfigError(name, f"is for the networks, not the {TEACHER} teacher")
    if args.resume:
        raise ConfigError("resume", f"is for the networks: the {TEACHER} teacher trains anew")
    claim(args, "training")
    m = train_teacher(args.data, args.out, folds=args.folds, fold=args.fold, seed=args.seed or 0)
    c = {"first_choice": float("nan"), "best": float("nan"), "random": float("nan")}
    c.update(m.get("val_choice", {}))
    print(
        f"{TEACHER} teacher: validation accuracy {m['val_accuracy']:.1%} (chance "
        f"{m['chance']:.1%}), AUC {m['val_auc']:.3f}, within-state AUC "
        f"{m['val_within_state_auc']:.3f}; a state's top-scored regrasp holds "
        f"{c['first_choice']:.1%} (the best of its regrasps {c['best']:.1%}, a random one "
        f"{c['random']:.1%}); wrote {args.out}/checkpoint.pt"
    )
    return 0


def _with_teacher(args, cfg):
    """``cfg`` with the student's options (refused without --teacher)."""
    if args.teacher is None:
        for name in ("teacher_actions", "teacher_weight"):
            if getattr(args, name) is not None:
                raise ConfigError(name, "needs --teacher CHECKPOINT")
        return cfg
    changes = {"teacher": str(args.teacher.resolve())}
    if args.teacher_actions is not None:
        changes["teacher_actions"] = args.teacher_actions
    if args.teacher_weight is not None:
        changes["teacher_weight"] = args.teacher_weight
    return replace(cfg, **changes)
