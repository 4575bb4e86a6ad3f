"""Run an exported tree in the real BehaviorTree.CPP (through ``behaviortreepy``).

Every skill is registered as a Python node that drives a world's leaves (the
:class:`llmgpbt.bt.Leaves` protocol, e.g. the office reference simulator's
``OfficeState``).  Two bindings of actions:

* ``"benchmark"`` (default): the node keeps the benchmark's private result
  (office-world.md section 5): when (re)started it clears the result only if
  the skill's reset condition holds, and returns a kept SUCCESS/FAILURE
  again without running the skill.  This is what a deployed tree needs to
  behave as it did in evolution.
* ``"native"``: a plain BehaviorTree.CPP ``StatefulActionNode``: ``onStart``
  starts the skill (RUNNING), ``onRunning`` runs it (SUCCESS/FAILURE), and a
  node that is restarted always runs its skill again.

:func:`compare_with_engine` ticks the same tree in BehaviorTree.CPP and in
:class:`llmgpbt.bt.TickEngine` on twin simulator states and reports the
first tick where the root statuses differ and whether the final terms agree.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence as Seq

from .._errors import ConfigError, LlmgpbtError
from ..bt import Action, ActionHooks, Condition, Leaves, Node, Status, TickEngine, to_tokens, walk
from ._btcpp import as_node, btcpp_id, to_btcpp_xml

__all__ = ["BtcppTree", "EpisodeTrace", "compare_with_engine", "run_engine_episode", "btcpp_available"]

_MODES = ("benchmark", "native")


def btcpp_available() -> bool:
    try:
        import behaviortreepy  # noqa: F401
    except ImportError:
        return False
    return True


def _bt():
    try:
        import behaviortreepy
    except ImportError:  # pragma: no cover - depends on the platform
        raise ConfigError("the BehaviorTree.CPP runtime check needs `behaviortreepy` "
                          "(pip install behaviortreepy; prebuilt for Linux x86_64)") from None
    return behaviortreepy


class BtcppTree:
    """A tree loaded into BehaviorTree.CPP with its leaves bound to ``leaves``."""

    def __init__(self, tree: "Node | str | Seq[str]", leaves: Leaves, *, mode: str = "benchmark") -> None:
        if mode not in _MODES:
            raise ConfigError(f"BehaviorTree.CPP binding mode must be one of {', '.join(_MODES)}, not {mode!r}")
        bt = _bt()
        self._bt = bt
        node = as_node(tree)
        self.xml = to_btcpp_xml(node, nodes_model=True)
        self.leaves = leaves
        self.mode = mode
        self._conds: dict[int, Callable[[], bool]] = {}
        self._acts: dict[int, ActionHooks] = {}
        self._results: dict[int, Status | None] = {}
        factory = bt.BehaviorTreeFactory()
        S = bt.NodeStatus
        self._S = S
        names = dict.fromkeys(n.name for n in walk(node) if isinstance(n, (Action, Condition)))
        for name in names:
            nid = btcpp_id(name)
            if name.endswith("?"):
                factory.register_simple_condition(nid, self._condition_cb(name))
            else:
                start, running, halted = self._action_cbs(name)
                factory.register_simple_stateful_action(nid, start, running, halted)
        self.tree = factory.create_tree_from_text(self.xml)

    # per node instance (uid): several occurrences of a skill are separate nodes
    def _condition_cb(self, name: str):
        S = None

        def tick(node) -> Any:
            nonlocal S
            S = self._S
            fn = self._conds.get(node.uid())
            if fn is None:
                fn = self._conds[node.uid()] = self.leaves.condition(name)
            return S.SUCCESS if fn() else S.FAILURE

        return tick

    def _hooks(self, node, name: str) -> ActionHooks:
        h = self._acts.get(node.uid())
        if h is None:
            h = self._acts[node.uid()] = self.leaves.action(name)
        return h

    def _execute(self, h: ActionHooks, uid: int):
        ok = h.execute()
        h.after()
        r = Status.SUCCESS if ok else Status.FAILURE
        self._results[uid] = r
        return self._S.SUCCESS if ok else self._S.FAILURE

    def _action_cbs(self, name: str):
        S = self._S
        native = self.mode == "native"

        def on_start(node):
            h = self._hooks(node, name)
            uid = node.uid()
            if native:
                h.start()
                return S.RUNNING
            # benchmark protocol: (re)initialised because not RUNNING
            if h.reset():
                self._results[uid] = None
            r = self._results.get(uid)
            if r is None:
                h.start()
                self._results[uid] = Status.RUNNING
                return S.RUNNING
            if r == Status.RUNNING:  # halted while running, reset condition false: run now
                return self._execute(h, uid)
            return S.SUCCESS if r == Status.SUCCESS else S.FAILURE

        def on_running(node):
            return self._execute(self._hooks(node, name), node.uid())

        def on_halted(node):  # the benchmark keeps the private result of a halted action
            return None

        return on_start, on_running, on_halted

    def tick(self) -> Status:
        s = self.tree.tick_exactly_once()
        S = self._S
        if s == S.SUCCESS:
            return Status.SUCCESS
        if s == S.FAILURE:
            return Status.FAILURE
        if s == S.RUNNING:
            return Status.RUNNING
        raise LlmgpbtError(f"BehaviorTree.CPP root returned {s}")  # pragma: no cover


@dataclass(frozen=True)
class EpisodeTrace:
    """Root statuses tick by tick and the episode's end (the rules of office-world.md section 6)."""

    statuses: tuple[Status, ...]
    terms: dict[str, float] | None


def _episode(tick: Callable[[], Status], max_ticks: int, max_failures: int, success_streak: int) -> list[Status]:
    out: list[Status] = []
    failures = streak = 0
    for _ in range(max_ticks):
        s = tick()
        out.append(s)
        if s == Status.FAILURE:
            failures += 1
            streak = 0
            if failures >= max_failures:
                break
        elif s == Status.SUCCESS:
            streak += 1
            if streak >= success_streak:
                break
        else:
            streak = 0
    return out


def _terms(leaves: Any) -> dict[str, float] | None:
    fn = getattr(leaves, "terms", None)
    return dict(fn()) if callable(fn) else None


def run_engine_episode(tree: "Node | str | Seq[str]", leaves: Leaves, *, engine: str = "llmgpbt",
                       mode: str = "benchmark", max_ticks: int = 60, max_failures: int = 5,
                       success_streak: int = 2) -> EpisodeTrace:
    """One episode of ``tree`` on ``leaves`` in ``engine`` ``"llmgpbt"`` (TickEngine), ``"btcpp"`` or ``"pytrees"``."""
    node = as_node(tree)
    if engine == "llmgpbt":
        tick = TickEngine(to_tokens(node), leaves).tick
    elif engine == "btcpp":
        tick = BtcppTree(node, leaves, mode=mode).tick
    elif engine == "pytrees":
        from ._pytrees import PyTreesRunner

        tick = PyTreesRunner(node, leaves).tick
    else:
        raise ConfigError(f"engine must be llmgpbt, btcpp or pytrees, not {engine!r}")
    statuses = _episode(tick, max_ticks, max_failures, success_streak)
    return EpisodeTrace(tuple(statuses), _terms(leaves))


@dataclass(frozen=True)
class Comparison:
    same: bool
    first_difference: int | None  # 0-based tick index where the root statuses differ
    reference: EpisodeTrace
    other: EpisodeTrace


def compare_with_engine(tree: "Node | str | Seq[str]", make_leaves: Callable[[], Leaves], *,
                        engine: str = "btcpp", mode: str = "benchmark", **episode: int) -> Comparison:
    """Tick ``tree`` in TickEngine and in ``engine`` on two fresh leaves from ``make_leaves()``.

    ``same`` is true when the root statuses agree tick for tick and the final
    terms (when the leaves report ``terms()``) are equal.
    """
    ref = run_engine_episode(tree, make_leaves(), engine="llmgpbt", **episode)
    other = run_engine_episode(tree, make_leaves(), engine=engine, mode=mode, **episode)
    first = next((i for i, (a, b) in enumerate(zip(ref.statuses, other.statuses)) if a != b), None)
    if first is None and len(ref.statuses) != len(other.statuses):
        first = min(len(ref.statuses), len(other.statuses))
    same = first is None and ref.terms == other.terms
    return Comparison(same, first, ref, other)


def random_tree(rng, names: Seq[str], *, max_depth: int = 4, max_children: int = 4, parallel: bool = True) -> Node:
    """A random tree over ``names`` (for differential tests); ``rng`` is a ``random.Random`` or numpy Generator."""
    from ..bt import Fallback, Parallel, Sequence

    def pick(seq):
        return seq[int(rng.integers(len(seq))) if hasattr(rng, "integers") else rng.randrange(len(seq))]

    def rnd() -> float:
        return float(rng.random())

    def build(d: int) -> Node:
        if d >= max_depth or (d > 0 and rnd() < 0.45):
            n = pick(list(names))
            return Condition(n) if n.endswith("?") else Action(n)
        k = 1 + int(rnd() * max_children)
        kids = tuple(build(d + 1) for _ in range(k))
        r = rnd()
        if parallel and r < 0.2:
            return Parallel(1 + int(rnd() * k), kids)
        return Sequence(kids) if r < 0.6 else Fallback(kids)

    return build(0)
