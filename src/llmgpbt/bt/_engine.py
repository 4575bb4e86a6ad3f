"""The tick engine: reactive control nodes and the two-tick action protocol.

Semantics are those of the GP-BT benchmark (office-world.md section 5),
quirks included.  The engine is generic: a world supplies, for every leaf
name, a condition check or an action's three hooks.  The tree is compiled
into flat lists once; ticking allocates nothing per tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Callable, Protocol, Sequence as Seq

from ._tree import CLOSE, FALLBACK, SEQUENCE, parallel_threshold

__all__ = ["Status", "ActionHooks", "Leaves", "TickEngine", "run_ticks"]


class Status(IntEnum):
    INVALID = 0
    SUCCESS = 1
    FAILURE = 2
    RUNNING = 3


@dataclass(frozen=True)
class ActionHooks:
    """What a world provides for one action.

    ``reset()`` says whether the action's kept result is cleared when the
    action is (re)started; ``start()`` runs on the tick the action goes
    RUNNING; ``execute()`` runs the skill's transition on the next tick and
    returns success.  ``after()`` (optional) runs after ``execute``.
    """

    reset: Callable[[], bool]
    execute: Callable[[], bool]
    start: Callable[[], None] = lambda: None
    after: Callable[[], None] = lambda: None


class Leaves(Protocol):
    """Binds leaf names to a world's state."""

    def condition(self, name: str) -> Callable[[], bool]: ...

    def action(self, name: str) -> ActionHooks: ...


_SEQ, _FB, _PAR, _ACT, _COND = range(5)
_NONE = -1  # an action's kept result before it ever started


class TickEngine:
    """A compiled tree bound to a world's leaves; ``tick()`` ticks the root once."""

    def __init__(self, tokens: Seq[str], leaves: Leaves) -> None:
        kind: list[int] = []
        children: list[list[int]] = []
        threshold: list[int] = []
        hooks: list[object] = []
        stack: list[int] = []
        for tok in tokens:
            if tok == CLOSE:
                stack.pop()
                continue
            i = len(kind)
            if stack:
                children[stack[-1]].append(i)
            children.append([])
            z = parallel_threshold(tok)
            threshold.append(z or 0)
            if tok == SEQUENCE or tok == FALLBACK or z is not None:
                kind.append(_SEQ if tok == SEQUENCE else _FB if tok == FALLBACK else _PAR)
                hooks.append(None)
                stack.append(i)
            elif tok.endswith("?"):
                kind.append(_COND)
                hooks.append(leaves.condition(tok))
            else:
                kind.append(_ACT)
                hooks.append(leaves.action(tok))
        self._kind = kind
        self._children = children
        self._threshold = threshold
        self._hooks = hooks
        n = len(kind)
        self.status = [Status.INVALID] * n
        self._result = [_NONE] * n
        self._decider = [-1] * n

    def tick(self) -> Status:
        return self._tick(0)

    def _tick(self, i: int) -> Status:
        k = self._kind[i]
        if k == _COND:
            s = Status.SUCCESS if self._hooks[i]() else Status.FAILURE  # type: ignore[operator]
        elif k == _ACT:
            s = self._tick_action(i)
        elif k == _PAR:
            s = self._tick_parallel(i)
        else:
            s = self._tick_control(i, Status.FAILURE if k == _SEQ else Status.SUCCESS)
        self.status[i] = s
        return s

    def _tick_action(self, i: int) -> Status:
        h: ActionHooks = self._hooks[i]  # type: ignore[assignment]
        if self.status[i] != Status.RUNNING and h.reset():
            self._result[i] = _NONE
        r = self._result[i]
        if r == _NONE:
            h.start()
            r = Status.RUNNING
        elif r == Status.RUNNING:
            r = Status.SUCCESS if h.execute() else Status.FAILURE
            h.after()
        self._result[i] = r
        return Status(r)

    def _tick_control(self, i: int, stop_on: Status) -> Status:
        kids = self._children[i]
        decider = kids[-1]
        result = Status.FAILURE if stop_on == Status.SUCCESS else Status.SUCCESS
        for c in kids:
            s = self._tick(c)
            if s == Status.RUNNING or s == stop_on:
                decider, result = c, s
                break
        else:
            self._decider[i] = decider  # nobody decided: remember the last child, halt nothing
            return result
        if decider != self._decider[i]:
            after = False
            for c in kids:
                if after and self.status[c] != Status.INVALID:
                    self._halt(c)
                if c == decider:
                    after = True
        self._decider[i] = decider
        return result

    def _tick_parallel(self, i: int) -> Status:
        kids = self._children[i]
        ok = failed = 0
        for c in kids:
            s = self._tick(c)
            ok += s == Status.SUCCESS
            failed += s == Status.FAILURE
        z = self._threshold[i]
        if ok >= z:
            result = Status.SUCCESS
        elif failed > len(kids) - z:
            result = Status.FAILURE
        else:
            return Status.RUNNING
        for c in kids:
            if self.status[c] == Status.RUNNING:
                self._halt(c)
        return result

    def _halt(self, i: int) -> None:
        self.status[i] = Status.INVALID
        if self._kind[i] in (_SEQ, _FB, _PAR):
            self._decider[i] = -1
            for c in self._children[i]:
                self._halt(c)


def run_ticks(engine: TickEngine, max_ticks: int = 60, max_failures: int = 5, success_streak: int = 2) -> int:
    """Tick the root until the episode ends (section 6); returns the ticks made."""
    failures = streak = 0
    for t in range(1, max_ticks + 1):
        s = engine.tick()
        if s == Status.FAILURE:
            failures += 1
            streak = 0
            if failures >= max_failures:
                return t
        elif s == Status.SUCCESS:
            streak += 1
            if streak >= success_streak:
                return t
        else:
            streak = 0
    return max_ticks
