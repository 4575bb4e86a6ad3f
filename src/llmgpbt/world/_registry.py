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

__all__ = ["register_world", "make_world", "world_names", "world_summary", "check_world", "WorldCheckError"]

_FACTORIES: dict[str, Callable[..., World]] = {}


def register_world(name: str, factory: Callable[..., World]) -> None:
    """Register ``factory(**options) -> World`` under ``name``."""
    _FACTORIES[name] = factory


def _office(**options: Any) -> World:
    """The benchmark's office pick-and-place world (office-world.md)."""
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


def world_summary(name: str) -> str:
    """One line about a world: the first docstring line of its factory (class or function)."""
    if name in _FACTORIES:
        doc = (_FACTORIES[name].__doc__ or "").strip()
        return doc.splitlines()[0] if doc else ""
    ep = _plugins().get(name)
    return f"plugin ({ep.value})" if ep is not None else ""


# -- conformance ----------------------------------------------------------------

class WorldCheckError(ConfigError):
    """A world breaks the world protocol; ``problems`` lists every finding."""

    def __init__(self, name: str, problems: list[str]) -> None:
        self.problems = tuple(problems)
        super().__init__(f"world {name!r} fails {len(problems)} conformance check(s):\n"
                         + "\n".join(f"  - {p}" for p in problems))


def _random_tokens(rng: Any, names: list[str], depth: int = 3) -> list[str]:
    from ..bt import to_tokens
    from ..bt import Action, Condition, Fallback, Sequence

    def build(d: int):
        if d >= depth or (d > 0 and rng.random() < 0.4):
            n = names[int(rng.integers(len(names)))]
            return Condition(n) if n.endswith("?") else Action(n)
        kids = tuple(build(d + 1) for _ in range(1 + int(rng.integers(3))))
        return Sequence(kids) if rng.random() < 0.5 else Fallback(kids)

    return list(to_tokens(build(0)))


def check_world(world: Any, *, seeds: int = 3, trees: int = 8, raise_on_error: bool = True) -> list[str]:
    """Check ``world`` against the world protocol (like Gymnasium's env checker).

    Checks: a name, a valid non-empty :class:`SkillCatalogue`, options as a
    mapping; ``default_weights()`` well formed and naming only terms the
    episodes report; every skill tickable alone; episodes from the same
    generator state reproducible; terms finite floats; ``completed`` a bool,
    ``ticks`` a non-negative int.  Returns the problems found (raises
    :class:`WorldCheckError` listing all of them unless ``raise_on_error`` is false).
    """
    import math
    from collections.abc import Mapping

    import numpy as np

    from ..bt import SkillCatalogue

    problems: list[str] = []
    name = getattr(world, "name", None)
    if not isinstance(name, str) or not name:
        problems.append("`name` must be a non-empty string")
        name = repr(world)
    cat = getattr(world, "catalogue", None)
    if not isinstance(cat, SkillCatalogue):
        problems.append(f"`catalogue` must be a SkillCatalogue, not {type(cat).__name__}")
        cat = None
    elif not cat.actions:
        problems.append("the catalogue has no action")
    else:
        try:
            if SkillCatalogue.from_dict(cat.to_dict()) != cat:
                problems.append("the catalogue does not survive to_dict/from_dict")
        except Exception as exc:  # noqa: BLE001 - report, do not crash
            problems.append(f"the catalogue does not survive to_dict/from_dict: {exc}")
        for s in cat:
            if not s.description.strip():
                problems.append(f"skill {s.name!r} has no description (the LLM prompt needs one)")
    if not isinstance(getattr(world, "options", None), Mapping):
        problems.append("`options` must be a mapping")
    if not callable(getattr(world, "run_episode", None)):
        problems.append("`run_episode(tokens, rng)` is missing")
    weights: Any = None
    try:
        weights = world.default_weights()
    except Exception as exc:  # noqa: BLE001
        problems.append(f"default_weights() raised {type(exc).__name__}: {exc}")
    if weights is not None:
        if not isinstance(weights, Mapping) or "nodes" not in weights or not isinstance(weights.get("terms"), Mapping):
            problems.append("default_weights() must be a mapping with 'nodes' and a 'terms' mapping")
            weights = None
        else:
            for k, v in weights["terms"].items():
                ok = isinstance(v, (tuple, list)) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v)
                if not ok or not math.isfinite(float(v[0])):
                    problems.append(f"default_weights() term {k!r}: expected (weight, power), got {v!r}")
    if cat is None or problems and any("run_episode" in p for p in problems):
        if raise_on_error and problems:
            raise WorldCheckError(name, problems)
        return problems

    def episode(tokens: list[str], seed: int):
        return world.run_episode(tokens, np.random.default_rng(seed))

    def check_result(res: Any, what: str) -> None:
        runs = getattr(res, "runs", None)
        if not runs:
            problems.append(f"{what}: run_episode must return an EpisodeResult with at least one run")
            return
        for r in runs:
            if not isinstance(r.completed, bool):
                problems.append(f"{what}: Run.completed must be a bool")
            if not isinstance(r.ticks, int) or r.ticks < 0:
                problems.append(f"{what}: Run.ticks must be a non-negative int")
            for k, v in r.terms.items():
                if not isinstance(v, (int, float)) or not math.isfinite(v):
                    problems.append(f"{what}: term {k!r} = {v!r} is not a finite number")
            if weights is not None:
                missing = [k for k in list(weights["terms"]) + list(weights.get("incomplete_rewards", {}))
                           if k not in r.terms]
                if missing:
                    problems.append(f"{what}: default_weights() names terms the episode does not report: {missing}")

    def same(a: Any, b: Any) -> bool:
        return [(dict(r.terms), r.completed, r.ticks) for r in a.runs] == [
            (dict(r.terms), r.completed, r.ticks) for r in b.runs]

    for s in cat:
        try:
            first = episode([s.name], 0)
            check_result(first, f"skill {s.name!r} alone")
            if not same(first, episode([s.name], 0)):
                problems.append(f"skill {s.name!r}: two episodes from the same generator state differ "
                                "(draw all randomness from the rng argument)")
        except Exception as exc:  # noqa: BLE001
            problems.append(f"skill {s.name!r} is not tickable: {type(exc).__name__}: {exc}")
    gen = np.random.default_rng(12345)
    names = list(cat.names)
    from ..bt import is_valid_tokens

    for t in range(trees):
        tokens = _random_tokens(gen, names)
        if not is_valid_tokens(tokens, names):
            continue
        for seed in range(seeds):
            try:
                a, b = episode(tokens, seed), episode(tokens, seed)
            except Exception as exc:  # noqa: BLE001
                problems.append(f"tree {' '.join(tokens)}: run_episode raised {type(exc).__name__}: {exc}")
                break
            check_result(a, f"tree {' '.join(tokens)}")
            if not same(a, b):
                problems.append(f"tree {' '.join(tokens)} seed {seed}: two episodes from the same generator state "
                                "differ (draw all randomness from the rng argument)")
    problems = list(dict.fromkeys(problems))
    if raise_on_error and problems:
        raise WorldCheckError(name, problems)
    return problems
