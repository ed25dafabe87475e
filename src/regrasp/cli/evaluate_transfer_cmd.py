"""`regrasp evaluate-transfer --checkpoint SIM_MODEL --data REAL_DIR --out DIR`: a
simulation-trained no-action model on recorded real grasps (``regrasp.evaluate.transfer``)."""

from __future__ import annotations

from pathlib import Path

from regrasp.cli.common import add_force, claim


def add_parser(sub) -> None:
    p = sub.add_parser(
        "evaluate-transfer",
        help="score real grasps (an import-fos folder) with a simulation-trained no-action model",
    )
    p.add_argument("--checkpoint", required=True, help="model folder or checkpoint.pt")
    p.add_argument("--data", type=Path, nargs="+", required=True, help="dataset folder(s)")
    p.add_argument("--out", type=Path, required=True, help="folder for transfer.json/.md")
    add_force(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from regrasp.data.dataset import dataset_roots
    from regrasp.evaluate.transfer import TRANSFER_TABLE, evaluate_transfer
    from regrasp.model.checkpoint import load_checkpoint

    load_checkpoint(args.checkpoint)  # both inputs checked before the folder is made
    dataset_roots(args.data)
    claim(args, "transfer")
    evaluate_transfer(args.checkpoint, args.data, args.out)
    print((args.out / TRANSFER_TABLE).read_text())
    print(f"wrote {args.out}/transfer.json, {TRANSFER_TABLE}, reliability.png")
    return 0
