"""Catalogue-only worlds: a YAML file with the skills and a small declarative effect model.

The world's state is a set of named boolean facts.  An action runs when its
``requires`` facts hold, may fail with probability ``p_fail``, and on
success sets its ``effects``; it takes ``seconds``.  A condition reads one
fact.  The episode is completed when every ``goal`` fact holds.  The cost
reads ``steps_to_goal``: the fewest actions that would still reach the goal
from the episode's final state (a gradient for the GP: a tree that gets
halfway scores better than one that does nothing).  The schema and its
errors are documented in docs/worlds.md.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping

import numpy as np

from .._errors import ConfigError, UnknownNameError, did_you_mean
from ..bt import ActionHooks, SkillCatalogue, is_condition_name
from ._protocol import Reference
from ._skillworld import SkillWorld
from ._yaml import catalogue_from_data, parse_yaml, read_text

__all__ = ["ActionModel", "DeclarativeWorld", "WorldModel", "load_world", "steps_to_goal", "world_model_from_data"]

#: fitness of a catalogue-only world unless its file gives ``weights``
DEFAULT_WEIGHTS: Mapping[str, Any] = MappingProxyType({
    "nodes": 0.5,
    "terms": {"steps_to_goal": (10.0, 1), "elapsed": (0.1, 1), "failures": (0.0, 1)},
    "incomplete": 100.0,
})
FactValues = tuple[tuple[str, bool], ...]


@dataclass(frozen=True)
class ActionModel:
    """What an action needs, does, risks and costs."""

    requires: FactValues = ()
    effects: FactValues = ()
    p_fail: float = 0.0
    seconds: float = 1.0


@dataclass(frozen=True)
class WorldModel:
    """A catalogue-only world: the skills, the facts' initial values, the goal, and each skill's model."""

    name: str
    catalogue: SkillCatalogue
    initial: FactValues
    goal: FactValues
    actions: Mapping[str, ActionModel]
    reads: Mapping[str, str]  # condition -> fact
    weights: Mapping[str, Any]
    task: str | None = None
    robot: str | None = None
    reference: Reference = Reference()


class _Where:
    """Error messages that name the file and the key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, key: str, message: str) -> ConfigError:
        return ConfigError(f"world {self.source}: {key}: {message}")


def _facts_map(value: Any, key: str, known: "set[str] | None", where: _Where) -> FactValues:
    if value is None:
        return ()
    if not isinstance(value, Mapping):
        raise where.error(key, f"expected a mapping of fact: true|false, got {type(value).__name__}")
    out = []
    for fact, v in value.items():
        if not isinstance(fact, str) or not fact:
            raise where.error(key, f"fact names are non-empty strings, not {fact!r}")
        if known is not None and fact not in known:
            raise where.error(key, f"unknown fact {fact!r}{did_you_mean(fact, known)}; the facts are the keys "
                                   f"of 'initial': {', '.join(sorted(known))}")
        if not isinstance(v, bool):
            raise where.error(f"{key}.{fact}", f"expected true or false, got {v!r}")
        out.append((fact, v))
    return tuple(out)


def _number(item: Mapping[str, Any], key: str, default: float, low: float, high: float, where: _Where,
            label: str) -> float:
    v = item.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not low <= v <= high:
        raise where.error(f"{label}.{key}", f"expected a number from {low:g} to {high:g}, got {v!r}")
    return float(v)


def _skill_models(data: Mapping[str, Any], facts: set[str],
                  where: _Where) -> tuple[dict[str, ActionModel], dict[str, str]]:
    actions: dict[str, ActionModel] = {}
    reads: dict[str, str] = {}
    for i, item in enumerate(data["skills"]):
        name = item["name"]
        label = f"skills[{i}] ({name!r})"
        if is_condition_name(name):
            stray = sorted(set(item) & {"requires", "effects", "p_fail", "seconds"})
            if stray:
                raise where.error(label, f"a condition only reads a fact; {stray[0]!r} belongs to actions")
            fact = item.get("reads", name[:-1])
            if not isinstance(fact, str) or fact not in facts:
                raise where.error(f"{label}.reads", f"unknown fact {fact!r}{did_you_mean(str(fact), facts)}; "
                                                    "give `reads: FACT` (default: the name without '?')")
            reads[name] = fact
            continue
        if "reads" in item:
            raise where.error(label, "'reads' belongs to conditions (names ending with '?')")
        actions[name] = ActionModel(_facts_map(item.get("requires"), f"{label}.requires", facts, where),
                                    _facts_map(item.get("effects"), f"{label}.effects", facts, where),
                                    _number(item, "p_fail", 0.0, 0.0, 1.0, where, label),
                                    _number(item, "seconds", 1.0, 0.0, 1e6, where, label))
    return actions, reads


def _text(data: Mapping[str, Any], key: str, where: _Where) -> str | None:
    v = data.get(key)
    if v is not None and (not isinstance(v, str) or not v.strip()):
        raise where.error(key, f"expected a non-empty text, got {v!r}")
    return v


def _reference(value: Any, where: _Where) -> Reference:
    if value is None:
        return Reference()
    if not isinstance(value, Mapping) or set(value) - {"best_fitness", "trees", "source"}:
        raise where.error("reference", "expected a mapping with best_fitness (a number), trees (name: tree text) "
                                       "and source (text)")
    best = value.get("best_fitness")
    if best is not None and (isinstance(best, bool) or not isinstance(best, (int, float)) or not math.isfinite(best)):
        raise where.error("reference.best_fitness", f"expected a number, got {best!r}")
    trees = value.get("trees") or {}
    if not isinstance(trees, Mapping) or not all(isinstance(t, str) for t in trees.values()):
        raise where.error("reference.trees", "expected a mapping of name: tree text")
    return Reference(None if best is None else float(best), tuple((str(k), v) for k, v in trees.items()),
                     str(value.get("source", f"declared in {where.source}")))


TERMS = ("steps_to_goal", "elapsed", "failures")


def _is_number(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def _weights(value: Any, where: _Where) -> Mapping[str, Any]:
    shape = (f"expected {{nodes: NUMBER, terms: {{TERM: [weight, power]}}, incomplete: NUMBER}} "
             f"with terms among {', '.join(TERMS)}")
    if not isinstance(value, Mapping) or not isinstance(value.get("terms"), Mapping) or set(value) - {
            "nodes", "terms", "incomplete"}:
        raise where.error("weights", shape)
    if not _is_number(value.get("nodes")) or not _is_number(value.get("incomplete", 0.0)):
        raise where.error("weights", shape)
    for term, wp in value["terms"].items():
        if term not in TERMS:
            raise where.error(f"weights.terms.{term}", f"unknown term{did_you_mean(str(term), TERMS)}; {shape}")
        if not isinstance(wp, (list, tuple)) or len(wp) != 2 or not all(_is_number(x) for x in wp):
            raise where.error(f"weights.terms.{term}", f"expected [weight, power], got {wp!r}")
    return {"nodes": value["nodes"], "terms": {k: tuple(v) for k, v in value["terms"].items()},
            "incomplete": value.get("incomplete", 0.0)}


def world_model_from_data(data: Any, source: str) -> WorldModel:
    """The model of a catalogue-only world from parsed YAML; errors name ``source`` and the key."""
    where = _Where(source)
    cat = catalogue_from_data(data, source)
    for key in ("initial", "goal"):
        if key not in data:
            raise where.error(key, "missing: a catalogue-only world needs 'initial' (the facts' values at the start) "
                                   "and 'goal' (the facts the task must make true)")
    initial = _facts_map(data["initial"], "initial", None, where)
    if not initial:
        raise where.error("initial", "expected at least one fact")
    facts = {f for f, _ in initial}
    goal = _facts_map(data["goal"], "goal", facts, where)
    if not goal:
        raise where.error("goal", "expected at least one fact")
    actions, reads = _skill_models(data, facts, where)
    weights = _weights(data.get("weights", DEFAULT_WEIGHTS), where)
    name = data.get("world", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise where.error("world", f"expected a non-empty name, got {name!r}")
    return WorldModel(name, cat, initial, goal, MappingProxyType(actions), MappingProxyType(reads),
                      MappingProxyType(dict(weights)), _text(data, "task", where), _text(data, "robot", where),
                      _reference(data.get("reference"), where))


_PROFILES = ("declared", "deterministic")
#: states explored to measure steps to the goal; beyond, the count of unmet goal facts stands in
MAX_STATES = 20_000
State = tuple[bool, ...]


def _successors(model: WorldModel, order: tuple[str, ...], state: State) -> set[State]:
    facts = dict(zip(order, state))
    out = set()
    for m in model.actions.values():
        if all(facts[f] == v for f, v in m.requires):
            nxt = dict(facts)
            nxt.update(m.effects)
            out.add(tuple(nxt[f] for f in order))
    return out


def steps_to_goal(model: WorldModel) -> dict[State, int] | None:
    """Fewest successful actions from each reachable state to the goal (unreachable: absent); None when too many states."""
    order = tuple(f for f, _ in model.initial)
    start = tuple(v for _, v in model.initial)
    parents: dict[State, set[State]] = {start: set()}
    todo = deque([start])
    while todo:
        state = todo.popleft()
        for nxt in _successors(model, order, state):
            if nxt not in parents:
                if len(parents) >= MAX_STATES:
                    return None
                parents[nxt] = set()
                todo.append(nxt)
            parents[nxt].add(state)
    goal = dict(model.goal)
    dist = {st: 0 for st in parents if all(dict(zip(order, st))[f] == v for f, v in goal.items())}
    todo = deque(dist)
    while todo:
        state = todo.popleft()
        for prev in parents[state]:
            if prev not in dist:
                dist[prev] = dist[state] + 1
                todo.append(prev)
    return dist


class DeclarativeWorld(SkillWorld):
    """A world run from a :class:`WorldModel` (a YAML file, no Python).

    ``profile="declared"`` (default) uses the skills' failure probabilities;
    ``"deterministic"`` sets them all to 0.
    """

    def __init__(self, model: WorldModel, profile: str = "declared") -> None:
        if profile not in _PROFILES:
            raise UnknownNameError(f"profile of world {model.name!r}", profile, _PROFILES)
        super().__init__(profile=profile)
        self.model = model
        self.name = model.name
        self.catalogue = model.catalogue
        self.default_task = model.task  # the file's task (None without one)
        self.robot_description = model.robot
        self._fail_scale = 0.0 if profile == "deterministic" else 1.0
        self._order = tuple(f for f, _ in model.initial)
        self._steps = steps_to_goal(model)
        # a state from which the goal cannot be reached costs more than any that can
        self._dead_end = 1 + max(self._steps.values(), default=len(model.actions)) if self._steps is not None else 0

    def default_weights(self) -> Mapping[str, Any]:
        return self.model.weights

    def reference(self) -> Reference:
        """The reference the file declares (``reference:``), else nothing known."""
        return self.model.reference

    def reset(self, rng: np.random.Generator) -> None:
        self.facts = dict(self.model.initial)
        self.elapsed = 0.0
        self.failures = 0

    def _holds(self, values: FactValues) -> bool:
        return all(self.facts[f] == v for f, v in values)

    def _steps_left(self) -> int:
        if self._steps is None:
            return sum(1 for f, v in self.model.goal if self.facts[f] != v)
        return self._steps.get(tuple(self.facts[f] for f in self._order), self._dead_end)

    def terms(self) -> dict[str, float]:
        return {"steps_to_goal": float(self._steps_left()), "elapsed": self.elapsed,
                "failures": float(self.failures)}

    def completed(self) -> bool:
        return self._holds(self.model.goal)

    def condition(self, name: str) -> Callable[[], bool]:
        fact = self.model.reads[name]
        return lambda: self.facts[fact]

    def action(self, name: str) -> ActionHooks:
        m = self.model.actions[name]
        last: list[bool | None] = [None]

        def execute() -> bool:
            self.elapsed += m.seconds
            if not self._holds(m.requires):
                ok = False
            elif self.chance(m.p_fail * self._fail_scale):
                self.failures += 1
                ok = False
            else:
                self.facts.update(m.effects)
                ok = True
            last[0] = ok
            return ok

        # an action with effects runs again whenever they do not hold; one without keeps a success
        needed = (lambda: not self._holds(m.effects)) if m.effects else (lambda: last[0] is not True)
        return ActionHooks(reset=needed, execute=execute)


def load_world(path: "str | Path", **options: Any) -> DeclarativeWorld:
    """A catalogue-only world from its YAML file (``make_world("path/to/world.yaml")`` calls this)."""
    p = Path(path)
    source = str(p)
    model = world_model_from_data(parse_yaml(read_text(p, "world"), f"world {source}"), source)
    try:
        return DeclarativeWorld(model, **options)
    except TypeError:
        raise ConfigError(f"world {source}: unknown options {sorted(options)}; a catalogue-only world takes "
                          f"profile={'|'.join(_PROFILES)}") from None
