"""The tick engine: reactive control nodes and the two-tick action protocol.

Semantics are those of the GP-BT benchmark, quirks included: reactive
control nodes restart from their first child on every tick, an action
takes two ticks and keeps its result (:class:`KeptAction`).  The engine is generic: a world supplies, for every leaf
name, a condition check or an action's three hooks.  The tree is compiled
into flat lists once; ticking allocates nothing per tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Callable, Protocol, Sequence as Seq

from ._tree import CLOSE, FALLBACK, SEQUENCE, is_condition_name, parallel_threshold

__all__ = [
    "Status",
    "ActionHooks",
    "Leaves",
    "KeptAction",
    "TickEngine",
    "EpisodeLimits",
    "EPISODE_LIMITS",
    "MAX_TICKS",
    "MAX_FAILURES",
    "SUCCESS_STREAK",
    "tick_episode",
    "run_ticks",
]

# The episode limits, written once: the Python engines use them through
# EPISODE_LIMITS, and the build writes them into the C engine's generated
# header (so keep them plain integer literals).
#: an episode ends after this many ticks of the root
MAX_TICKS = 60
#: ... or when the root has returned FAILURE this many times
MAX_FAILURES = 5
#: ... or when the root has returned SUCCESS this many ticks in a row
SUCCESS_STREAK = 2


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


class KeptAction:
    """The kept-result rule of the benchmark's actions, for one action node.

    An action keeps its last result.  When it is ticked while not RUNNING
    it is (re)started: its kept result is cleared only if the skill's
    ``reset()`` condition holds.  Then a cleared result starts the skill
    (RUNNING), a RUNNING result runs the skill's transition (SUCCESS or
    FAILURE), and a kept SUCCESS/FAILURE is returned again without running
    anything.  A halted action keeps its result.  Every Python engine (the
    tick engine, the BehaviorTree.CPP and py_trees bindings) uses this
    class; the C engine (``tick_action`` in ``_fast.c``) implements the
    same rule.
    """

    __slots__ = ("hooks", "result")

    def __init__(self, hooks: ActionHooks) -> None:
        self.hooks = hooks
        self.result: Status | None = None

    def restart(self) -> None:
        """The action is ticked while not RUNNING: forget the kept result if the reset condition holds."""
        if self.hooks.reset():
            self.result = None

    def step(self) -> Status:
        """Start the skill, run it, or return the kept result; the new result is kept."""
        r = self.result
        if r is None:
            self.hooks.start()
            r = Status.RUNNING
        elif r == Status.RUNNING:
            r = Status.SUCCESS if self.hooks.execute() else Status.FAILURE
            self.hooks.after()
        self.result = r
        return r

    def tick(self, running: bool) -> Status:
        """One tick of the action; ``running`` is whether the node's last status was RUNNING."""
        if not running:
            self.restart()
        return self.step()


class Leaves(Protocol):
    """Binds leaf names to a world's state."""

    def condition(self, name: str) -> Callable[[], bool]: ...

    def action(self, name: str) -> ActionHooks: ...


_SEQ, _FB, _PAR, _ACT, _COND = range(5)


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
            elif is_condition_name(tok):
                kind.append(_COND)
                hooks.append(leaves.condition(tok))
            else:
                kind.append(_ACT)
                hooks.append(KeptAction(leaves.action(tok)))
        self._kind = kind
        self._children = children
        self._threshold = threshold
        self._hooks = hooks
        n = len(kind)
        self.status = [Status.INVALID] * n
        self._decider = [-1] * n

    def tick(self) -> Status:
        return self._tick(0)

    def _tick(self, i: int) -> Status:
        k = self._kind[i]
        if k == _COND:
            s = Status.SUCCESS if self._hooks[i]() else Status.FAILURE  # type: ignore[operator]
        elif k == _ACT:
            s = self._hooks[i].tick(self.status[i] == Status.RUNNING)  # type: ignore[union-attr]
        elif k == _PAR:
            s = self._tick_parallel(i)
        else:
            s = self._tick_control(i, Status.FAILURE if k == _SEQ else Status.SUCCESS)
        self.status[i] = s
        return s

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


@dataclass(frozen=True)
class EpisodeLimits:
    """When an episode ends: after ``max_ticks`` ticks, the ``max_failures``-th root FAILURE,
    or ``success_streak`` root SUCCESSes in a row."""

    max_ticks: int = MAX_TICKS
    max_failures: int = MAX_FAILURES
    success_streak: int = SUCCESS_STREAK


#: the benchmark's episode limits
EPISODE_LIMITS = EpisodeLimits()


def tick_episode(tick: Callable[[], Status], limits: EpisodeLimits = EPISODE_LIMITS) -> tuple[Status, ...]:
    """Tick a root (any tick function) until the episode ends; the root's statuses, tick by tick."""
    out: list[Status] = []
    failures = streak = 0
    for _ in range(limits.max_ticks):
        s = tick()
        out.append(s)
        if s == Status.FAILURE:
            failures += 1
            streak = 0
            if failures >= limits.max_failures:
                break
        elif s == Status.SUCCESS:
            streak += 1
            if streak >= limits.success_streak:
                break
        else:
            streak = 0
    return tuple(out)


def run_ticks(engine: TickEngine, max_ticks: int = MAX_TICKS, max_failures: int = MAX_FAILURES,
              success_streak: int = SUCCESS_STREAK) -> int:
    """Tick the engine's root until the episode ends (:func:`tick_episode`); returns the ticks made."""
    return len(tick_episode(engine.tick, EpisodeLimits(max_ticks, max_failures, success_streak)))
