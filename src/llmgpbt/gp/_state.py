"""Checks of saved run state read back from disk: field types, trees, random state, settings.

A checkpoint is data from a file a user may have edited: each field is
checked for presence and type before use, so a damaged file gives one clear
:class:`ConfigError` naming the field, never a KeyError or a wrong result.
Every search method's checkpoint uses these checks.
"""

from __future__ import annotations

import math
import random
from typing import Any, Callable, Mapping

from .._errors import ConfigError

__all__ = ["FIELD_CHECKS", "check_fields", "check_trees", "check_rng_state", "differences"]


def _is_count(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v)


def _is_fitness_list(v: Any) -> bool:
    # -inf is a legal fitness (a NaN result is stored as -inf); NaN is not
    return isinstance(v, list) and all(_is_number(x) for x in v)


#: name -> (what it must be, predicate): the field kinds of saved state
FIELD_CHECKS: dict[str, tuple[str, Callable[[Any], bool]]] = {
    "count": ("a whole number >= 0", _is_count),
    "number": ("a number", _is_number),
    "seconds": ("a number of seconds >= 0", lambda v: _is_number(v) and v >= 0),
    "text": ("a string", lambda v: isinstance(v, str)),
    "fitness list": ("a list of numbers", _is_fitness_list),
    "tree list": ("a list of trees (lists of strings)",
                  lambda v: isinstance(v, list) and all(isinstance(t, list) and all(isinstance(x, str) for x in t)
                                                        for t in v)),
    "rng": ("a random generator state [version, [625 whole numbers], gauss]",
            lambda v: isinstance(v, list) and len(v) == 3 and isinstance(v[1], list)),
    "object": ("an object", lambda v: isinstance(v, dict)),
}


def check_fields(state: Any, fields: Mapping[str, str], where: str) -> None:
    """Every name of ``fields`` (name -> a kind of :data:`FIELD_CHECKS`) present in ``state`` with its type."""
    if not isinstance(state, dict):
        raise ConfigError(f"{where}: expected a JSON object, found {type(state).__name__}")
    for name, kind in fields.items():
        if name not in state:
            raise ConfigError(f"{where}: field {name!r} is missing (expected {FIELD_CHECKS[kind][0]})")
        what, ok = FIELD_CHECKS[kind]
        if not ok(state[name]):
            shown = repr(state[name])
            shown = shown if len(shown) <= 60 else shown[:57] + "..."
            raise ConfigError(f"{where}: field {name!r} must be {what}, not {shown}")


def check_trees(trees: list, is_valid: Callable[[tuple[str, ...]], bool], known: Callable[[str], bool],
                where: str, name: str) -> list[tuple[str, ...]]:
    """The trees of field ``name`` as tuples, each valid over the run's node set (else ConfigError)."""
    out = []
    for i, tree in enumerate(trees, 1):
        t = tuple(tree)
        if not t or not is_valid(t):
            unknown = sorted({x for x in t if not known(x)})
            why = f"unknown token(s) {', '.join(map(repr, unknown[:5]))}" if unknown else "not a well-formed tree"
            raise ConfigError(f"{where}: {name} tree {i} is not a valid tree over the run's node set ({why})")
        out.append(t)
    return out


def check_rng_state(value: list, where: str) -> tuple:
    """A ``random.Random`` state from its JSON form (lists instead of tuples); ConfigError if unusable."""
    version, internal, gauss = value
    state = (version, tuple(internal), gauss)
    try:
        random.Random().setstate(state)
    except (ValueError, TypeError, OverflowError):
        raise ConfigError(f"{where}: field 'rng' is not a state of Python's random generator") from None
    return state


def differences(saved: Any, now: Any, path: str = "") -> list[str]:
    """What differs between two JSON values, one line per setting: ``"params.population: 30 in the run, 20 now"``."""
    if isinstance(saved, dict) and isinstance(now, dict):
        out: list[str] = []
        for key in sorted(set(saved) | set(now), key=str):
            sub = f"{path}.{key}" if path else str(key)
            if key not in saved:
                out.append(f"{sub}: not set in the run, {_short(now[key])} now")
            elif key not in now:
                out.append(f"{sub}: {_short(saved[key])} in the run, not set now")
            else:
                out += differences(saved[key], now[key], sub)
        return out
    if saved == now and type(saved) is type(now):
        return []
    return [f"{path or 'settings'}: {_short(saved)} in the run, {_short(now)} now"]


def _short(value: Any) -> str:
    text = repr(value) if not isinstance(value, str) else value
    return text if len(text) <= 80 else text[:77] + "..."
