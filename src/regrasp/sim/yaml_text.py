"""Reading YAML as a user wrote it: UTF-8 text (else an error naming the file and byte) and
no key given twice in one mapping (YAML itself lets the last one win silently)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from regrasp.errors import RegraspError, first_line


class UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader refusing a key given twice in one mapping (the last would win)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep)


def load_unique_keys(text: str, source: str) -> Any:
    """``yaml.safe_load`` that refuses duplicate keys; any YAML error is a one-line
    RegraspError naming ``source`` and the line."""
    try:
        return yaml.load(text, Loader=UniqueKeyLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        what = getattr(exc, "problem", None) or first_line(exc)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise RegraspError(f"{source}: not valid YAML: {what}{at}") from exc


def read_utf8(path: Path) -> str:
    """The file's text; RegraspError naming the file when it is not UTF-8."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise RegraspError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
