"""What several subcommands share: the output folder's claim (``fileio.claim_folder``), the
training options of `train` and `crossval`."""

from __future__ import annotations

from pathlib import Path

from regrasp import fileio
from regrasp.model.config import PRECISIONS


def add_force(parser) -> None:
    parser.add_argument("--force", action="store_true",
                        help="write into --out even if another command made it or it holds "
                             "other files")  # fmt: skip


def claim(args, kind: str) -> Path:
    """``args.out`` made or checked as a ``kind`` folder (``--force`` overrides)."""
    return fileio.claim_folder(args.out, kind, args.force)


def add_training_options(parser) -> None:
    """--workers, --precision and --threads (``train.config.train_config``'s overrides)."""
    parser.add_argument("--workers", type=int, default=None, help="DataLoader workers")
    parser.add_argument("--precision", default="auto", choices=PRECISIONS,
                        help="bf16: bfloat16 autocast (float32 weights and loss); auto: bf16 "
                             "where the device computes it natively")  # fmt: skip
    parser.add_argument("--threads", type=int, default=None,
                        help="PyTorch threads (default: the cores no other process keeps "
                             "busy at the start; kept for the run, as the weights depend on "
                             "it)")  # fmt: skip


def add_planner_options(parser) -> None:
    """--objective, --search, --kappa, --trust-region (``policy.build.build_policy``)."""
    from regrasp.plan.objectives import OBJECTIVES
    from regrasp.policy.build import SEARCHES

    parser.add_argument("--objective", default="max_success", choices=OBJECTIVES,
                        help="pessimistic: mean - kappa x std of an ensemble's "
                             "members")  # fmt: skip
    parser.add_argument("--search", default="random", choices=SEARCHES)
    add_kappa(parser)
    parser.add_argument("--trust-region", type=float, default=0.0,
                        help="cem: start at the current grasp with this fraction of each "
                             "range as the spread (0: the whole range)")  # fmt: skip


def add_kappa(parser) -> None:
    """--kappa (``plan.objectives``: ``pessimistic_value``)."""
    parser.add_argument("--kappa", type=float, default=1.0,
                        help="an ensemble's: the weight on its members' spread in the "
                             "pessimistic objective and in min_force's test against the "
                             "threshold, mean - kappa x std (1; one model: no effect)")  # fmt: skip


def add_lift_options(parser) -> None:
    """--lift-rule, --lift-margin, --stay-near-start, --unsure-fallback
    (``policy.learned.LearnedPolicy``)."""
    from regrasp.policy.base import LIFT_RULES, UNSURE_FALLBACKS

    parser.add_argument("--lift-rule", default="threshold", choices=LIFT_RULES,
                        help="keep_unless_better: also lift a closed grasp as it is when no "
                             "regrasp is predicted better by more than --lift-margin")  # fmt: skip
    parser.add_argument("--lift-margin", type=float, default=0.0,
                        help="in the planner's objective (0)")  # fmt: skip
    parser.add_argument("--stay-near-start", action="store_true",
                        help="learned: every regrasp ends within one regrasp's range of the "
                             "episode's start pose, where the training data's grasps are "
                             "(not the paper's)")  # fmt: skip
    parser.add_argument("--unsure-fallback", default="lift", choices=UNSURE_FALLBACKS,
                        help="learned: at the regrasp limit, lift the grasp it has (the "
                             "paper's), or look again and grasp the new fit's centroid at 10 N "
                             "as the cylinder baseline does (not the paper's)")  # fmt: skip
