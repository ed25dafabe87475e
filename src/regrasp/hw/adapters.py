"""User-provided drivers (an arm, a frame source), by the name their package registers.

A config never names an arbitrary importable callable (``subprocess:Popen`` would run a
command, the code execution that YAML's ``!!python`` tags are refused for): it names an
adapter that an installed package registers as an entry point in the group
``regrasp.adapters``, e.g. in that package's pyproject.toml::

    [project.entry-points."regrasp.adapters"]
    my_sawyer = "my_robot.arm:SawyerArm"

and robot.yaml says ``adapter: my_sawyer``. Adapters are built only for a real run, never in
a dry run.
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Any

from regrasp.errors import ConfigError

ADAPTER_GROUP = "regrasp.adapters"


def registered_adapters() -> dict[str, Any]:
    """Name -> entry point of every adapter the installed packages register."""
    return {ep.name: ep for ep in entry_points(group=ADAPTER_GROUP)}


def check_adapter_name(name: str, what: str) -> None:
    """``name`` is a registered adapter (ConfigError naming ``what`` otherwise); nothing is
    imported."""
    known = registered_adapters()
    if not isinstance(name, str) or name not in known:
        listed = ", ".join(sorted(known)) or "none"
        raise ConfigError(
            what,
            f"{name!r} is not a registered adapter (registered: {listed}); a package "
            f'registers its driver in [project.entry-points."{ADAPTER_GROUP}"]',
        )


def load_adapter(name: str, options: dict[str, Any], what: str) -> Any:
    """The registered adapter ``name`` built with ``options``; ConfigError names ``what``
    (the config key) when it cannot be."""
    check_adapter_name(name, what)
    ep = registered_adapters()[name]
    try:
        cls = ep.load()
    except (ImportError, AttributeError) as exc:
        raise ConfigError(what, f"{name!r} ({ep.value}) cannot be imported ({exc})") from exc
    try:
        return cls(**options)
    except TypeError as exc:
        raise ConfigError(what, f"{name!r} does not take these options ({exc})") from exc
