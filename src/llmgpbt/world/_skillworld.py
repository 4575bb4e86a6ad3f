"""A base class that makes a world written in Python a few methods long."""

from __future__ import annotations

import copy
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .._errors import ConfigError, did_you_mean
from ..bt import EPISODE_LIMITS, ActionHooks, SkillCatalogue, TickEngine, is_condition_name, run_ticks
from ._protocol import EpisodeResult, Run, World

__all__ = ["SkillWorld"]


class SkillWorld(World):
    """Base class that makes a Python world a few methods long (docs/worlds.md).

    Subclass it, set ``name`` and ``catalogue`` (e.g. ``load_catalogue(path)``),
    and implement:

    * ``reset(self, rng)``: set up one episode's state on ``self`` (draw all
      randomness from ``rng``, also in the skills: ``self.rng`` / ``self.chance(p)``);
    * one method per skill: action ``open_door`` -> ``def open_door(self) -> bool``
      (runs the skill, returns success); condition ``door_open?`` ->
      ``def door_open(self) -> bool`` (or ``is_door_open``);
    * optionally ``<action>_needed(self) -> bool``: the action's reset
      condition (its kept result is forgotten and it runs again when it is
      restarted); default: a failure is forgotten, a success is kept;
      optionally ``<action>_started(self)``: called when the action goes RUNNING;
    * ``terms(self) -> dict[str, float]``, ``completed(self) -> bool`` and
      ``default_weights(self)`` (see :class:`llmgpbt.fitness.Weights`);
    * optionally the rest of :class:`World`: ``default_task``,
      ``robot_description``, ``render_top_view()``, ``reference()``.

    It provides the :class:`llmgpbt.bt.Leaves` binding, the tick engine and
    the episode loop (``max_ticks``, ``max_failures``, ``success_streak``).
    Every episode runs on a shallow copy of the world, so a world object can
    be shared by threads; put per-episode state in ``reset``.
    """

    name: str = "skill-world"
    catalogue: SkillCatalogue
    # the benchmark's episode rules (bt's one home); a world may set its own
    max_ticks: int = EPISODE_LIMITS.max_ticks
    max_failures: int = EPISODE_LIMITS.max_failures
    success_streak: int = EPISODE_LIMITS.success_streak

    def __init__(self, **options: Any) -> None:
        self.options = MappingProxyType(dict(options))
        self.rng: np.random.Generator = np.random.default_rng(0)

    # -- to implement --------------------------------------------------------
    def reset(self, rng: np.random.Generator) -> None:  # pragma: no cover - abstract
        raise NotImplementedError(f"{type(self).__name__}.reset(rng) sets up an episode")

    def terms(self) -> dict[str, float]:  # pragma: no cover - abstract
        raise NotImplementedError(f"{type(self).__name__}.terms() returns the fitness terms")

    def completed(self) -> bool:
        return False

    def default_weights(self) -> Mapping[str, Any]:  # pragma: no cover - abstract
        raise NotImplementedError(f"{type(self).__name__}.default_weights() describes the cost")

    # -- helpers ---------------------------------------------------------------
    def chance(self, p: float) -> bool:
        """True with probability ``p`` (no random draw when ``p`` is 0)."""
        return p > 0 and float(self.rng.random()) < p

    def _method(self, name: str) -> Callable[[], Any]:
        condition = is_condition_name(name)
        base = name[:-1] if condition else name
        candidates = ("is_" + base, base) if condition else (base,)
        for c in candidates:
            m = getattr(self, c, None)
            if callable(m):
                return m
        methods = [a for a in dir(self) if not a.startswith("_") and callable(getattr(self, a, None))]
        raise ConfigError(f"world {self.name!r}: skill {name!r} has no method {candidates[-1]!r}"
                           f"{did_you_mean(candidates[-1], methods)}")

    # -- Leaves protocol ------------------------------------------------------
    def condition(self, name: str) -> Callable[[], bool]:
        m = self._method(name)
        return lambda: bool(m())

    def action(self, name: str) -> ActionHooks:
        run = self._method(name)
        needed = getattr(self, name + "_needed", None)
        started = getattr(self, name + "_started", None)
        last: list[bool | None] = [None]

        def execute() -> bool:
            ok = bool(run())
            last[0] = ok
            return ok

        reset = (lambda: bool(needed())) if callable(needed) else (lambda: last[0] is not True)
        return ActionHooks(reset=reset, execute=execute, start=started if callable(started) else (lambda: None))

    # -- episodes --------------------------------------------------------------
    def simulate(self, tokens: Sequence[str], rng: np.random.Generator) -> tuple["SkillWorld", int]:
        """Run one episode; returns the episode's world copy (its final state) and the ticks made."""
        sim = copy.copy(self)
        sim.rng = rng
        sim.reset(rng)
        engine = TickEngine(tuple(tokens), sim)
        ticks = run_ticks(engine, sim.max_ticks, sim.max_failures, sim.success_streak)
        return sim, ticks

    def run_episode(self, tokens: Sequence[str], rng: np.random.Generator) -> EpisodeResult:
        sim, ticks = self.simulate(tokens, rng)
        terms = {k: float(v) for k, v in sim.terms().items()}
        return EpisodeResult((Run(terms, bool(sim.completed()), ticks),))

    def __repr__(self) -> str:
        opts = ", ".join(f"{k}={v!r}" for k, v in self.options.items())
        return f"{type(self).__name__}({opts})"