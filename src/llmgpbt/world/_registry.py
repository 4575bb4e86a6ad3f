"""World registry: names -> factories, with "did you mean" and plugins.

Worlds are found four ways: registered in code (:func:`register_world`),
installed packages advertising an entry point in the ``llmgpbt.worlds``
group, a ``"package.module:Factory"`` string (the module must be importable:
installed, or on ``PYTHONPATH``), or the path of a catalogue-only world's
YAML file (``"worlds/kettle.yaml"``).
"""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points
from typing import Any, Callable

from .._errors import ConfigError, UnknownNameError
from ._protocol import World

__all__ = ["register_world", "make_world", "world_names", "world_summary"]

_FACTORIES: dict[str, Callable[..., World]] = {}


def register_world(name: str, factory: Callable[..., World]) -> None:
    """Register ``factory(**options) -> World`` under ``name``."""
    _FACTORIES[name] = factory


def _office(**options: Any) -> World:
    """A robot fetches a cube and places it on a table in an office (the GP-BT benchmark; scenarios 1-3)."""
    from .office import OfficeWorld

    return OfficeWorld(**options)


register_world("office", _office)


def _door(**options: Any) -> World:
    """Get into a room through a closed (1) or locked (2) door and close it behind you."""
    from .door import DoorWorld

    return DoorWorld(**options)


register_world("door", _door)


def _plugins() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group="llmgpbt.worlds")}


def world_names() -> list[str]:
    """Registered and installed world names."""
    return sorted(set(_FACTORIES) | set(_plugins()))


def _load_object(spec: str) -> Any:
    module_name, _, attr = spec.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ConfigError(f"world {spec!r}: cannot import module {module_name!r} ({exc})") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ConfigError(f"world {spec!r}: module {module_name!r} has no attribute {attr!r}") from None
    return obj


def _is_world_file(name: str) -> bool:
    return name.lower().endswith((".yaml", ".yml", ".json"))


def make_world(name: str, **options: Any) -> World:
    """Build a world by registered name, plugin name, ``module:Factory`` or path of a world YAML file."""
    if _is_world_file(name) and name not in _FACTORIES:
        from ._declarative import load_world

        return load_world(name, **options)
    if name in _FACTORIES:
        factory = _FACTORIES[name]
    elif ":" in name:
        factory = _load_object(name)
    else:
        plugins = _plugins()
        if name not in plugins:
            raise UnknownNameError("world", name, world_names())
        factory = plugins[name].load()
    try:
        world = factory(**options)
    except TypeError as exc:
        raise ConfigError(f"world {name!r}: bad options {sorted(options)}: {exc}") from None
    if not isinstance(world, World):
        members = ("name", "catalogue", "options", "run_episode", "default_weights", "default_task",
                   "robot_description", "known_nodes", "run_seeded", "render_top_view", "reference")
        missing = [m for m in members if not hasattr(world, m)]
        raise ConfigError(f"world {name!r}: the factory made a {type(world).__name__} without {', '.join(missing)}; "
                          "subclass llmgpbt.world.World (or SkillWorld) for the defaults (docs/worlds.md)")
    return world


def world_summary(name: str) -> str:
    """One line about a world: the first docstring line of its factory (class or function)."""
    if name in _FACTORIES:
        doc = (_FACTORIES[name].__doc__ or "").strip()
        return doc.splitlines()[0] if doc else ""
    ep = _plugins().get(name)
    return f"plugin ({ep.value})" if ep is not None else ""
