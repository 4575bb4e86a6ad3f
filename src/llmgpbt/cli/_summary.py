"""What ``plan`` and ``evolve`` share: the search options, and the summary (the figure, how good it is, how to
reproduce it)."""

from __future__ import annotations

import json
import shlex
from typing import Any, Mapping, Sequence, TextIO

from ._common import DEFAULT_WORLD, nonneg_int, positive_int

__all__ = ["add_search_options", "evaluate_command", "outcome_lines", "print_lines", "search_option_errors"]

#: world options that ``llmgpbt evaluate`` takes as flags of their own
_FLAGS = ("scenario", "profile", "skills")


def add_search_options(g: Any, *, budget_help: str) -> None:
    """``--method``, ``--budget``, ``--reevaluate``: the same in ``plan`` and ``evolve``."""
    from ..pipeline import METHODS

    g.add_argument("--method", default=METHODS[0], choices=METHODS,
                   help="the search: refine (default: llmgpbt's refinement search, few episodes) or paper "
                        "(the published GP exactly)")
    g.add_argument("--budget", type=positive_int, default=None, dest="episode_budget", metavar="EPISODES",
                   help=f"stop at this many episodes (simulations{budget_help})")
    g.add_argument("--reevaluate", type=nonneg_int, default=None, metavar="N",
                   help="re-evaluate the returned tree on N fresh episodes, seeded as `llmgpbt evaluate --seed "
                        "SEED --episodes N` (default 20, or 100 where its outcomes vary; 0: none)")


def evaluate_command(tree: str, world: str, options: Mapping[str, Any], seed: int, episodes: int) -> str:
    """The ``llmgpbt evaluate`` command line that reproduces a re-evaluated figure exactly."""
    parts = ["llmgpbt", "evaluate", tree]
    if world != DEFAULT_WORLD:
        parts += ["--world", world]
    for key, value in options.items():
        if key in _FLAGS and isinstance(value, (str, int)) and not isinstance(value, bool):
            parts += [f"--{key}", str(value)]
        else:  # read back as JSON when it is JSON, else as text: a text that looks like JSON is quoted
            parts += ["--world-option", f"{key}={_option_text(value)}"]
    parts += ["--seed", str(seed), "--episodes", str(episodes)]
    return " ".join(shlex.quote(p) for p in parts)


def _option_text(value: Any) -> str:
    if not isinstance(value, str):
        return json.dumps(value)
    try:
        json.loads(value)
    except ValueError:
        return value
    return json.dumps(value)


def outcome_lines(tree: Sequence[str], search_fitness: float, reevaluated: Any, best_known: float | None,
                  world: str, options: Mapping[str, Any], *, width: int = 12) -> list[str]:
    """The fitness next to the world's reference, the completion rate, and the command reproducing them."""
    text = " ".join(tree)
    known = "" if best_known is None else f"; best known {best_known:.4f}"
    if reevaluated is None:
        return [f"{'fitness':<{width}}{search_fitness:.4f} (as the search saw it; not re-evaluated){known}"]
    r = reevaluated
    spread = f", sd {r.fitness_std:.4f}" if r.episodes > 1 else ""
    return [
        f"{'fitness':<{width}}{r.fitness_mean:.4f} (re-evaluated on {r.episodes} episodes{spread}){known}; "
        f"the search saw {search_fitness:.4f}",
        f"{'completed':<{width}}{r.completed_rate:.0%} of the {r.episodes} re-evaluation episodes",
        f"{'reproduce':<{width}}{evaluate_command(text, world, options, r.seed, r.episodes)}",
    ]


def print_lines(lines: Sequence[str], stream: TextIO) -> None:
    for line in lines:
        print(line, file=stream)


def search_option_errors(method: str, given: Mapping[str, Any]) -> None:
    """Options of the paper's GP given with another method: an error naming them (they would mean nothing)."""
    from .._errors import ConfigError

    wrong = [flag for flag, value in given.items() if value is not None]
    if method != "paper" and wrong:
        raise ConfigError(f"{', '.join(wrong)}: setting(s) of --method paper (the published GP); --method {method} "
                          "stops on its own once it has converged (bound it with --budget EPISODES)")
