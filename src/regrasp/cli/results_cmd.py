"""`regrasp results RUN_DIR... [--out FILE.md]`: the results tables of run folders;
`regrasp results --keep RUN --into DIR`: keep a run's figures in the repository;
`regrasp results --update FILE.md [--check]`: rewrite FILE's tables from the kept folders."""

from __future__ import annotations

from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "results",
        help="Table 2 and minimum-force tables from run folders; keep a run's figures "
        "(--keep) and write the README's tables from kept ones (--update)",
    )
    p.add_argument("run_dirs", nargs="*", type=Path, help="evaluation, min-force or demo folders")
    p.add_argument("--out", type=Path, default=None, help="write the Markdown here too")
    p.add_argument(
        "--keep",
        type=Path,
        default=None,
        metavar="RUN",
        help="copy RUN's figures and configs (no episodes, checkpoints or data) --into DIR",
    )
    p.add_argument("--into", type=Path, default=None, help="with --keep: a new folder")
    p.add_argument(
        "--update",
        type=Path,
        default=None,
        metavar="FILE.md",
        help="rewrite every `<!-- results FOLDER -->` block of FILE from FOLDER (relative to "
        "FILE's folder)",
    )
    p.add_argument("--check", action="store_true", help="with --update: change nothing; exit 1 "
                   "when a block is not what its folder gives")  # fmt: skip
    p.set_defaults(run=run)


def run(args) -> int:
    from regrasp import fileio
    from regrasp.errors import ConfigError

    modes = [bool(args.run_dirs), args.keep is not None, args.update is not None]
    if sum(modes) != 1:
        raise ConfigError("results", "give run folders, or --keep RUN --into DIR, or --update FILE")
    if args.keep is not None:
        return _keep(args)
    if args.update is not None:
        return _update(args)
    from regrasp.evaluate.results import results_markdown

    text = results_markdown(args.run_dirs)
    if args.out is not None:
        fileio.write_text(args.out, text)
    print(text, end="")
    return 0


def _keep(args) -> int:
    from regrasp.errors import ConfigError
    from regrasp.evaluate.kept import keep

    if args.into is None:
        raise ConfigError("into", "--keep needs --into DIR, a folder that does not exist yet")
    files = keep(args.keep, args.into)
    print(f"kept {len(files)} files of {args.keep} in {args.into}")
    return 0


def _update(args) -> int:
    from regrasp import fileio
    from regrasp.evaluate.kept import update_markdown

    path: Path = args.update
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    text, changed = update_markdown(path.read_text(), path.parent)
    if args.check:
        for folder in changed:
            print(f"{path}: the block of {folder} is not what {folder} gives")
        return 1 if changed else 0
    if changed:
        fileio.write_text(path, text)
    print(
        f"{path}: {len(changed)} block(s) rewritten"
        + (f" ({', '.join(changed)})" if changed else "")
    )
    return 0
