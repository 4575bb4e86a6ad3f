"""How a search is run (folder, checkpoints, resume, budget, callbacks): shared by every search method.

The method's own settings live in its params object (:class:`GPParams` for
the paper's GP); everything about *running* it lives here, so every method
takes the same ``run=RunOptions(...)``.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, fields
from typing import Any, Callable, Mapping, Sequence

from .._errors import ConfigError

__all__ = ["RunOptions", "as_rng", "params_from_dict"]


def _is_whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


@dataclass(frozen=True)
class RunOptions:
    """Options of one search run, whatever the method.

    ``out``: the run folder (records written as the run goes; locked while
    the run writes there); ``checkpoint_every``: a checkpoint every N
    generations / steps (0: none; on resume, 0 keeps the run's own cadence);
    ``resume``: continue the run in ``out`` exactly (an error if ``out``
    holds no run with a checkpoint); ``force``: overwrite an existing
    finished or unfinished run in ``out`` (without it, that is an error);
    ``seeded``: ``evaluate`` takes ``(tokens, seed)`` (else ``(tokens)``);
    ``progress(record)``: called after each generation / step; ``settings``:
    JSON-able, stored with the run and compared on resume; ``evaluated``:
    fitness values already simulated by the caller (not simulated, nor
    counted, again); ``patience_if(best_tree)``: must also hold for a
    patience stop; ``budget``: stop before spending more than this many
    episodes (``None``: no episode budget); ``title``: the curve's title;
    ``log(message)``: told where a resumed run continues.
    """

    out: "str | None" = None
    checkpoint_every: int = 0
    resume: bool = False
    force: bool = False
    seeded: bool = True
    progress: Callable[[dict], None] | None = None
    settings: Mapping[str, Any] | None = None
    evaluated: Mapping[Sequence[str], float] | None = None
    patience_if: Callable[[tuple[str, ...]], bool] | None = None
    budget: int | None = None
    title: str = ""
    log: Callable[[str], None] | None = None

    def check(self) -> None:
        """ConfigError when the options contradict each other or are out of range."""
        if not _is_whole(self.checkpoint_every) or self.checkpoint_every < 0:
            raise ConfigError(f"checkpoint_every must be a whole number >= 0, not {self.checkpoint_every!r}")
        if self.checkpoint_every and self.out is None:
            raise ConfigError("checkpointing needs an output directory (out)")
        if self.resume and self.out is None:
            raise ConfigError("resume needs the output directory of the run (out)")
        if self.resume and self.force:
            raise ConfigError("resume continues the run in out and force overwrites it: choose one")
        if self.budget is not None and (not _is_whole(self.budget) or self.budget < 1):
            raise ConfigError(f"budget must be a whole number of episodes >= 1, not {self.budget!r}")


def as_rng(rng: "random.Random | int | None", who: str) -> tuple[random.Random, int | None]:
    """(generator, seed or None) of a search's ``rng`` argument: a ``random.Random`` or an int seed."""
    if isinstance(rng, random.Random):
        return rng, None
    if isinstance(rng, int) and not isinstance(rng, bool):
        return random.Random(rng), rng
    raise ConfigError(f"{who} needs rng: a random.Random or an int seed, not {rng!r}")


def params_from_dict(cls: type, data: Mapping[str, Any], what: str) -> Any:
    """``cls(**data)`` for a params dataclass, refusing names it does not have (stored settings, files)."""
    unknown = sorted(set(data) - {f.name for f in fields(cls)})
    if unknown:
        raise ConfigError(f"{what}: unknown setting(s) {', '.join(unknown)}")
    return cls(**dict(data))
