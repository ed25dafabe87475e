"""User-provided drivers (an arm, a frame source) named by their import path."""

from __future__ import annotations

import importlib
from typing import Any

from regrasp.errors import ConfigError


def load_adapter(spec: str, options: dict[str, Any], what: str) -> Any:
    """``package.module:Class`` imported and built with ``options``; ConfigError names
    ``what`` (the config key) when it cannot be."""
    module, _, name = spec.partition(":")
    if not module or not name:
        raise ConfigError(what, f"must be 'package.module:Class', got {spec!r}")
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(what, f"{spec!r} cannot be imported ({exc})") from exc
    try:
        return cls(**options)
    except TypeError as exc:
        raise ConfigError(what, f"{spec!r} does not take these options ({exc})") from exc
