"""A corrupt chunk anywhere in a shard, a copied shard, a removed one: found, named, and on
resume quarantined and collected again."""

from __future__ import annotations

import shutil

import h5py
import pytest
from tests.conftest import TEST_OBJECTS

from regrasp.cli.main import EXIT_INPUT, main
from regrasp.data.dataset import GraspDataset
from regrasp.data.shards import BROKEN_SUFFIX, DatasetError, list_shards, verify_shard


def _corrupt_first_chunk(shard, field="rgb"):
    with h5py.File(shard, "r") as f:
        info = f[field].id.get_chunk_info(0)
    with open(shard, "r+b") as fh:
        fh.seek(info.byte_offset + info.size // 2)
        fh.write(b"\xde\xad\xbe\xef\xde\xad\xbe\xef")


@pytest.fixture
def copied(small_dataset, tmp_path):
    out = tmp_path / "d"
    shutil.copytree(small_dataset, out)
    return out


def test_a_corrupt_early_chunk_is_named_by_verify_and_by_reading(copied, capsys):
    first = list_shards(copied)[0]
    original = first.read_bytes()
    _corrupt_first_chunk(first)
    problem = verify_shard(first)
    assert problem is not None and first.name in problem
    assert "trials 0-2" in problem and "field rgb, row 0" in problem
    assert main(["dataset", "verify", str(copied)]) == EXIT_INPUT
    out = capsys.readouterr().out
    assert f"problem: {first}" in out
    assert main(["dataset", "info", str(copied), "--verify"]) == EXIT_INPUT
    capsys.readouterr()
    with pytest.raises(DatasetError, match=first.name):
        GraspDataset(copied)[0]
    # Resuming the collection quarantines the shard and collects its trials again, identically.
    args = [
        "collect",
        "--objects",
        str(TEST_OBJECTS),
        "--trials",
        "6",
        "--seed",
        "7",
        "--shard-trials",
        "3",
        "--out",
        str(copied),
        "--no-progress",
    ]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "quarantined" in err and first.name in err
    assert (copied / (first.name + BROKEN_SUFFIX)).is_file()
    assert first.read_bytes() == original
    assert main(["dataset", "verify", str(copied)]) == 0
    assert "quarantined (found corrupt, not read)" in capsys.readouterr().out


def test_copied_and_removed_shards_are_reported(copied, capsys):
    first, second = list_shards(copied)
    shutil.copy(first, copied / "shard-0000010-0003.h5")  # the same trials under another name
    assert main(["dataset", "info", str(copied)]) == EXIT_INPUT
    assert "trial 0 is in both" in capsys.readouterr().out
    (copied / "shard-0000010-0003.h5").unlink()
    first.unlink()
    assert main(["dataset", "info", str(copied)]) == 0
    assert "missing trials 0-2" in capsys.readouterr().out
