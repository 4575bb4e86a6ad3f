"""The world checker: small ``check_*`` functions, ``check_world`` composing them.

Like Gymnasium's environment checker: every problem is collected (not just
the first), and a world that runs but whose goal no tree reaches gets a
warning rather than an error.
"""

from __future__ import annotations

import math
import random
import warnings
from collections.abc import Mapping
from typing import Any, Iterable, Sequence

import numpy as np

from .._errors import ConfigError, LlmgpbtError
from ..bt import SkillCatalogue, is_valid_tokens, random_tokens, tokenize
from ._protocol import Reference

__all__ = ["WorldCheckError", "WorldCheckWarning", "check_catalogue", "check_episode_result", "check_goal_reachable",
           "check_interface", "check_random_trees", "check_skills", "check_weights", "check_world"]


class WorldCheckError(ConfigError):
    """A world breaks the world protocol; ``problems`` lists every finding."""

    def __init__(self, name: str, problems: Sequence[str]) -> None:
        self.problems = tuple(problems)
        super().__init__(f"world {name!r} fails {len(problems)} conformance check(s):\n"
                         + "\n".join(f"  - {p}" for p in problems))


class WorldCheckWarning(UserWarning):
    """A world runs, but something about it is probably not what its author meant (e.g. an unreachable goal)."""


def _random_trees(catalogue: SkillCatalogue, n: int, seed: int, sizes: Sequence[int] = (3, 5, 7, 9)) -> Iterable[
        tuple[str, ...]]:
    """``n`` random valid trees over the catalogue (the package's one random-tree maker), of the given sizes in turn."""
    rng = random.Random(seed)
    for i in range(n):
        try:
            yield random_tokens(sizes[i % len(sizes)], catalogue, rng, attempts=100)
        except ConfigError:  # no valid tree of that size over these skills: skipped
            continue


def _random_sequences(actions: Sequence[str], n: int, seed: int) -> Iterable[list[str]]:
    """``n`` sequences of all the actions in random orders (a chain of steps is what random trees rarely draw)."""
    gen = np.random.default_rng(seed)
    for _ in range(n):
        order = [actions[int(i)] for i in gen.permutation(len(actions))]
        yield ["s(", *order, ")"] if len(order) > 1 else order


# -- the parts -------------------------------------------------------------------

def check_catalogue(cat: Any) -> list[str]:
    """A non-empty SkillCatalogue with at least one action, descriptions, surviving to_dict/from_dict."""
    if not isinstance(cat, SkillCatalogue):
        return [f"`catalogue` must be a SkillCatalogue, not {type(cat).__name__}"]
    if not cat.actions:
        return ["the catalogue has no action"]
    problems = []
    try:
        if SkillCatalogue.from_dict(cat.to_dict()) != cat:
            problems.append("the catalogue does not survive to_dict/from_dict")
    except Exception as exc:  # noqa: BLE001 - report, do not crash
        problems.append(f"the catalogue does not survive to_dict/from_dict: {exc}")
    problems += [f"skill {s.name!r} has no description (the LLM prompt needs one)"
                 for s in cat if not s.description.strip()]
    return problems


def _term_problems(terms: Mapping[str, Any]) -> list[str]:
    problems = []
    for k, v in terms.items():
        ok = isinstance(v, (tuple, list)) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v)
        if not ok or not math.isfinite(float(v[0])):
            problems.append(f"default_weights() term {k!r}: expected (weight, power), got {v!r}")
    return problems


def check_weights(world: Any) -> tuple[list[str], Mapping[str, Any] | None]:
    """(problems, weights): ``default_weights()`` is a mapping with 'nodes' and a 'terms' mapping of (weight, power)."""
    try:
        weights = world.default_weights()
    except Exception as exc:  # noqa: BLE001
        return [f"default_weights() raised {type(exc).__name__}: {exc}"], None
    if not isinstance(weights, Mapping) or "nodes" not in weights or not isinstance(weights.get("terms"), Mapping):
        return ["default_weights() must be a mapping with 'nodes' and a 'terms' mapping"], None
    return _term_problems(weights["terms"]), weights


def check_interface(world: Any) -> list[str]:
    """The members every world has: name, options, run_episode, and the World defaults well formed."""
    problems = []
    if not isinstance(getattr(world, "name", None), str) or not world.name:
        problems.append("`name` must be a non-empty string")
    if not isinstance(getattr(world, "options", None), Mapping):
        problems.append("`options` must be a mapping")
    if not callable(getattr(world, "run_episode", None)):
        problems.append("`run_episode(tokens, rng)` is missing")
    missing = [m for m in ("default_task", "robot_description", "known_nodes", "run_seeded", "render_top_view",
                           "reference") if not hasattr(world, m)]
    if missing:
        problems.append(f"missing {', '.join(missing)}: subclass llmgpbt.world.World (or SkillWorld) for the defaults")
        return problems
    for member in ("default_task", "robot_description"):
        value = getattr(world, member)
        if value is not None and (not isinstance(value, str) or not value.strip()):
            problems.append(f"`{member}` must be None or a non-empty string, not {value!r}")
    cat = getattr(world, "catalogue", None)
    if isinstance(cat, SkillCatalogue) and not set(cat.names) <= set(world.known_nodes):
        problems.append(f"`known_nodes` lacks catalogue skills {sorted(set(cat.names) - set(world.known_nodes))}")
    return problems + _reference_problems(world)


def _reference_problems(world: Any) -> list[str]:
    try:
        ref = world.reference()
    except Exception as exc:  # noqa: BLE001
        return [f"reference() raised {type(exc).__name__}: {exc}"]
    if not isinstance(ref, Reference):
        return [f"reference() must return a llmgpbt.world.Reference, not {type(ref).__name__}"]
    problems = []
    if ref.best_fitness is not None and not math.isfinite(ref.best_fitness):
        problems.append(f"reference().best_fitness must be None or finite, not {ref.best_fitness!r}")
    for name, text in ref.trees:
        try:
            tokens = tokenize(text)
        except LlmgpbtError as exc:
            problems.append(f"reference tree {name!r} does not parse: {exc}")
            continue
        if not is_valid_tokens(tokens, world.known_nodes):
            problems.append(f"reference tree {name!r} is not a valid tree over the world's nodes")
    return problems


def check_episode_result(res: Any, what: str, weights: Mapping[str, Any] | None = None) -> list[str]:
    """An EpisodeResult with runs: ``completed`` bools, ``ticks`` >= 0, finite terms naming every weighted term."""
    runs = getattr(res, "runs", None)
    if not runs:
        return [f"{what}: run_episode must return an EpisodeResult with at least one run"]
    problems = []
    for r in runs:
        if not isinstance(r.completed, bool):
            problems.append(f"{what}: Run.completed must be a bool")
        if not isinstance(r.ticks, int) or r.ticks < 0:
            problems.append(f"{what}: Run.ticks must be a non-negative int")
        problems += [f"{what}: term {k!r} = {v!r} is not a finite number" for k, v in r.terms.items()
                     if not isinstance(v, (int, float)) or not math.isfinite(v)]
        if weights is not None:
            missing = [k for k in [*weights["terms"], *weights.get("incomplete_rewards", {})] if k not in r.terms]
            if missing:
                problems.append(f"{what}: default_weights() names terms the episode does not report: {missing}")
    return problems


def _same(a: Any, b: Any) -> bool:
    return [(dict(r.terms), r.completed, r.ticks) for r in a.runs] == [
        (dict(r.terms), r.completed, r.ticks) for r in b.runs]


def _episode(world: Any, tokens: Sequence[str], seed: int) -> Any:
    return world.run_episode(list(tokens), np.random.default_rng(seed))


_NOT_REPRODUCIBLE = "two episodes from the same generator state differ (draw all randomness from the rng argument)"


def check_skills(world: Any, weights: Mapping[str, Any] | None = None) -> list[str]:
    """Every skill is tickable alone, gives a well-formed result, and reproducibly."""
    problems = []
    for s in world.catalogue:
        try:
            first = _episode(world, [s.name], 0)
            problems += check_episode_result(first, f"skill {s.name!r} alone", weights)
            if not _same(first, _episode(world, [s.name], 0)):
                problems.append(f"skill {s.name!r}: {_NOT_REPRODUCIBLE}")
        except Exception as exc:  # noqa: BLE001
            problems.append(f"skill {s.name!r} is not tickable: {type(exc).__name__}: {exc}")
    return problems


def check_random_trees(world: Any, weights: Mapping[str, Any] | None = None, *, trees: int = 8,
                       seeds: int = 3) -> list[str]:
    """Random trees run without error, give well-formed results, and the same result from the same seed."""
    problems = []
    for tokens in _random_trees(world.catalogue, trees, 12345):
        text = " ".join(tokens)
        for seed in range(seeds):
            try:
                a, b = _episode(world, tokens, seed), _episode(world, tokens, seed)
            except Exception as exc:  # noqa: BLE001
                problems.append(f"tree {text}: run_episode raised {type(exc).__name__}: {exc}")
                break
            problems += check_episode_result(a, f"tree {text}", weights)
            if not _same(a, b):
                problems.append(f"tree {text} seed {seed}: {_NOT_REPRODUCIBLE}")
    return problems


def _completes(world: Any, tokens: Sequence[str], seeds: int) -> bool:
    return any(_episode(world, tokens, seed).completed for seed in range(seeds))


def check_goal_reachable(world: Any, trees: Iterable["str | Sequence[str]"] = (), *, tries: int = 200,
                         seeds: int = 3, seed: int = 0) -> str | None:
    """Is the goal reachable?  None when a tree completes the task, else a warning text.

    Tried in turn: the world's reference trees, ``trees`` (e.g. the LLM's), then
    about ``tries`` random trees over the catalogue, a quarter of them sequences
    of all the actions in random orders (up to ``seeds`` episodes each).
    """
    names = set(world.known_nodes)
    given = [text for _, text in world.reference().trees] + list(trees)
    tried = 0
    for tree in given:
        tokens = tokenize(tree) if isinstance(tree, str) else list(tree)
        if is_valid_tokens(tokens, names):
            tried += 1
            if _completes(world, tokens, seeds):
                return None
    randoms = [_random_sequences(list(world.catalogue.actions), tries // 4 + 1, seed)]
    randoms.append(_random_trees(world.catalogue, 3 * (tries // 4), seed, sizes=(2, 3, 4, 5, 6, 8, 10, 12)))
    for tokens in (t for group in randoms for t in group):
        if _completes(world, tokens, seeds):
            return None
    return (f"is the goal reachable? no tree completed the task: {tried} reference or given tree(s) and about "
            f"{tries} random trees, {seeds} episode(s) each; check that the skills' effects can make the "
            "episode's `completed` true (e.g. that an action sets the fact the goal needs)")


def check_world(world: Any, *, seeds: int = 3, trees: int = 8, raise_on_error: bool = True,
                candidates: Iterable["str | Sequence[str]"] = (), tries: int = 200) -> list[str]:
    """Check ``world`` against the world interface (like Gymnasium's env checker).

    Checks: a name, a valid non-empty :class:`SkillCatalogue`, options as a
    mapping, the :class:`World` members well formed (reference trees valid);
    ``default_weights()`` well formed and naming only terms the episodes
    report; every skill tickable alone; episodes from the same generator
    state reproducible; terms finite floats; ``completed`` a bool, ``ticks`` a
    non-negative int.  Returns the problems found (raises
    :class:`WorldCheckError` listing all of them unless ``raise_on_error`` is
    false).  When there is none, it warns (:class:`WorldCheckWarning`) if no
    reference tree, none of ``candidates`` and none of ``tries`` random trees
    completes the task.
    """
    problems = check_interface(world)
    cat = getattr(world, "catalogue", None)
    cat_problems = check_catalogue(cat)
    problems += cat_problems
    weight_problems, weights = check_weights(world)
    problems += weight_problems
    runnable = isinstance(cat, SkillCatalogue) and cat.actions and callable(getattr(world, "run_episode", None))
    if runnable:
        problems += check_skills(world, weights) + check_random_trees(world, weights, trees=trees, seeds=seeds)
    problems = list(dict.fromkeys(problems))
    name = world.name if isinstance(getattr(world, "name", None), str) and world.name else repr(world)
    if problems:
        if raise_on_error:
            raise WorldCheckError(name, problems)
        return problems
    message = check_goal_reachable(world, candidates, tries=tries, seeds=seeds)
    if message:
        warnings.warn(f"world {name!r}: {message}", WorldCheckWarning, stacklevel=2)
    return problems
