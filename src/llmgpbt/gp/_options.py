"""How a search is run (folder, checkpoints, resume, budget, callbacks): shared by every search method.

The method's own settings live in its params object (:class:`GPParams` for
the paper's GP); everything about *running* it lives here, so every method
takes the same ``run=RunOptions(...)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

__all__ = ["RunOptions"]


@dataclass(frozen=True)
class RunOptions:
    """Options of one search run, whatever the method.

    ``out``: the run folder (records written as the run goes);
    ``checkpoint_every``: a checkpoint every N generations / steps (0: none);
    ``resume``: continue the run in ``out`` exactly; ``force``: overwrite an
    existing finished or unfinished run in ``out``; ``seeded``: ``evaluate``
    takes ``(tokens, seed)`` (else ``(tokens)``); ``progress(record)``: called
    after each generation / step; ``settings``: JSON-able, stored with the run
    and compared on resume; ``evaluated``: fitness values already simulated by
    the caller (not simulated, nor counted, again); ``patience_if(best_tree)``:
    must also hold for a patience stop; ``budget``: stop once this many
    episodes were spent (``None``: no episode budget).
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
