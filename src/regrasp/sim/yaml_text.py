"""Reading YAML as a user wrote it: UTF-8 text (else an error naming the file and byte), no
key given twice in one mapping (YAML itself lets the last one win silently), and no document
that aliases expand beyond ``MAX_EXPANDED_NODES`` values (a "billion laughs" file of a few
hundred bytes would otherwise take minutes and gigabytes to walk)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from regrasp.errors import RegraspError, first_line

MAX_EXPANDED_NODES = 100_000  # values in a document with its aliases expanded


def expanded_nodes(node: yaml.Node) -> int:
    """How many values ``node`` holds with every alias expanded (an alias is composed as the
    anchored node itself, so shared nodes are counted once per use, computed once each)."""
    sizes: dict[int, int] = {}
    visiting: set[int] = set()
    stack = [(node, False)]
    while stack:
        n, children_done = stack.pop()
        if id(n) in sizes:
            continue
        if not children_done:
            if id(n) in visiting:  # an alias inside its own anchor: endless when expanded
                raise yaml.YAMLError("an alias refers to a node that contains it (refused)")
            visiting.add(id(n))
        kids = []
        if isinstance(n, yaml.SequenceNode):
            kids = list(n.value)
        elif isinstance(n, yaml.MappingNode):
            kids = [x for pair in n.value for x in pair]
        if children_done:
            sizes[id(n)] = 1 + sum(sizes.get(id(k), 0) for k in kids)
            visiting.discard(id(n))
            continue
        stack.append((n, True))
        stack.extend((k, False) for k in kids if id(k) not in sizes)
    return sizes[id(node)]


class UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader refusing a key given twice in one mapping (the last would win) and
    a document whose aliases expand beyond ``MAX_EXPANDED_NODES`` values."""

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None and expanded_nodes(node) > MAX_EXPANDED_NODES:
            raise yaml.YAMLError(
                f"its aliases expand to more than {MAX_EXPANDED_NODES:,} values (refused)"
            )
        return node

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
