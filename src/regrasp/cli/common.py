"""What several subcommands share: the output folder's claim (``fileio.claim_folder``)."""

from __future__ import annotations

from pathlib import Path

from regrasp import fileio


def add_force(parser) -> None:
    parser.add_argument("--force", action="store_true",
                        help="write into --out even if another command made it or it holds "
                             "other files")  # fmt: skip


def claim(args, kind: str) -> Path:
    """``args.out`` made or checked as a ``kind`` folder (``--force`` overrides)."""
    return fileio.claim_folder(args.out, kind, args.force)
