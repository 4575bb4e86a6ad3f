"""World registry: names -> factories, with "did you mean" and plugins.

Worlds are found three ways: registered in code (:func:`register_world`),
installed packages advertising an entry point in the ``llmgpbt.worlds``
group, or a ``"package.module:Factory"`` string.
"""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points
from typing import Any, Callable

from .._errors import ConfigError, UnknownNameError
from ._protocol import World

__all__ = ["register_world", "make_world", "world_names"]

_FACTORIES: dict[str, Callable[..., World]] = {}


def register_world(name: str, factory: Callable[..., World]) -> None:
    """Register ``factory(**options) -> World`` under ``name``."""
    _FACTORIES[name] = factory


def _office(**options: Any) -> World:
    from .office import OfficeWorld

    return OfficeWorld(**options)


register_world("office", _office)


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


def make_world(name: str, **options: Any) -> World:
    """Build a world by registered name, plugin name or ``module:Factory``."""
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
        return factory(**options)
    except TypeError as exc:
        raise ConfigError(f"world {name!r}: bad options {sorted(options)}: {exc}") from None
