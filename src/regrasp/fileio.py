"""Atomic file writes: a reader never sees half a file, and a crash keeps the old one."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from PIL import Image


def _replace_from_temp(path: Path, write) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_png(path: Path, image: Image.Image) -> None:
    _replace_from_temp(path, lambda tmp: image.save(tmp, format="PNG"))


def write_text(path: Path, text: str) -> None:
    _replace_from_temp(path, lambda tmp: Path(tmp).write_text(text))
