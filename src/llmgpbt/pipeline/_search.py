"""One dispatch for the search methods: ``search(method, ...)`` runs the refinement search or the paper's GP.

``plan``, ``llmgpbt evolve`` and the experiments all go through here, so a
method name means the same search everywhere.
"""

from __future__ import annotations

import random
from dataclasses import fields
from typing import Any, Callable, Sequence

from .._errors import ConfigError, UnknownNameError
from ..gp import GPParams, GPResult, NodeSet, RefineParams, RunOptions, evolve, refine

__all__ = ["METHODS", "check_method", "method_params", "search"]

#: the search methods, the default first: "refine" (llmgpbt's refinement search), "paper" (the published GP)
METHODS = ("refine", "paper")


def _params_class(method: str) -> type:
    check_method(method)
    return GPParams if method == "paper" else RefineParams


def check_method(method: str) -> str:
    """``method`` if it names a search method, else an UnknownNameError listing them."""
    if method not in METHODS:
        raise UnknownNameError("search method", str(method), METHODS)
    return method


def method_params(method: str, **settings: Any) -> Any:
    """The params object of ``method`` from ``settings``; ``None`` values mean "the method's default".

    A setting the method does not have is an error naming it (``--patience``
    means nothing to a method without generations), never silently dropped.
    """
    cls = _params_class(method)
    known = {f.name for f in fields(cls)}
    given = {k: v for k, v in settings.items() if v is not None}
    foreign = sorted(set(given) - known)
    if foreign:
        listed = ", ".join(f"--{k.replace('_', '-')}" for k in foreign)
        raise ConfigError(f"{listed} do(es) not apply to --method {method} (its settings: {', '.join(sorted(known))})")
    return cls(**given)


def search(method: str, initial: Sequence[Sequence[str]] | None, evaluate: Callable[..., float], *,
           nodes: NodeSet, rng: "random.Random | int", params: Any = None, map: Any = None,
           run: RunOptions = RunOptions()) -> GPResult:
    """Run the search ``method`` from ``initial`` trees; ``evaluate(tokens, seed) -> float``, one episode.

    ``params`` is the method's params object (``GPParams`` for ``paper``,
    ``RefineParams`` for ``refine``; ``None``: its defaults); ``run`` says how
    it runs (folder, resume, episode budget, callbacks), the same for every
    method.
    """
    cls = _params_class(method)
    params = cls() if params is None else params
    if not isinstance(params, cls):
        raise ConfigError(f"--method {method} takes {cls.__name__} settings, not {type(params).__name__}")
    if method == "paper":
        return evolve(initial, evaluate, params=params, rng=rng, nodes=nodes, map=map, run=run)
    return refine(initial, evaluate, params=params, rng=rng, nodes=nodes, map=map, run=run)
