"""Run an exported tree in the real BehaviorTree.CPP (through ``behaviortreepy``).

Every skill is registered as a Python node that drives a world's leaves (the
:class:`llmgpbt.bt.Leaves` protocol, e.g. the office reference simulator's
``OfficeState``).  Two bindings of actions:

* ``"benchmark"`` (default): the node keeps the benchmark's private result
  (:class:`llmgpbt.bt.KeptAction`): when (re)started it clears the result only if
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
from ..bt import (
    EPISODE_LIMITS,
    Action,
    Condition,
    EpisodeLimits,
    KeptAction,
    Leaves,
    Node,
    Status,
    TickEngine,
    from_tokens,
    is_condition_name,
    random_tokens,
    split_leaves,
    tick_episode,
    to_tokens,
    walk,
)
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
        self._acts: dict[int, KeptAction] = {}
        factory = bt.BehaviorTreeFactory()
        S = bt.NodeStatus
        self._S = S
        names = dict.fromkeys(n.name for n in walk(node) if isinstance(n, (Action, Condition)))
        for name in names:
            nid = btcpp_id(name)
            if is_condition_name(name):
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

    def _action(self, node, name: str) -> KeptAction:
        kept = self._acts.get(node.uid())
        if kept is None:
            kept = self._acts[node.uid()] = KeptAction(self.leaves.action(name))
        return kept

    def _status(self, s: Status):
        S = self._S
        return S.SUCCESS if s == Status.SUCCESS else S.FAILURE if s == Status.FAILURE else S.RUNNING

    def _action_cbs(self, name: str):
        S = self._S
        native = self.mode == "native"

        def on_start(node):
            kept = self._action(node, name)
            if native:
                kept.hooks.start()
                return S.RUNNING
            # BT.CPP calls onStart exactly when the node is ticked while not RUNNING: the kept-result rule
            return self._status(kept.tick(running=False))

        def on_running(node):
            kept = self._action(node, name)
            if native:
                ok = kept.hooks.execute()
                kept.hooks.after()
                return S.SUCCESS if ok else S.FAILURE
            return self._status(kept.tick(running=True))

        def on_halted(node):  # the kept result of a halted action stays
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
    """Root statuses tick by tick until the episode ended (:func:`llmgpbt.bt.tick_episode`), and the final terms."""

    statuses: tuple[Status, ...]
    terms: dict[str, float] | None


def _terms(leaves: Any) -> dict[str, float] | None:
    fn = getattr(leaves, "terms", None)
    return dict(fn()) if callable(fn) else None


def run_engine_episode(tree: "Node | str | Seq[str]", leaves: Leaves, *, engine: str = "llmgpbt",
                       mode: str = "benchmark", max_ticks: int = EPISODE_LIMITS.max_ticks,
                       max_failures: int = EPISODE_LIMITS.max_failures,
                       success_streak: int = EPISODE_LIMITS.success_streak) -> EpisodeTrace:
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
    statuses = tick_episode(tick, EpisodeLimits(max_ticks, max_failures, success_streak))
    return EpisodeTrace(statuses, _terms(leaves))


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


def random_tree(rng, names: Seq[str], *, nodes: tuple[int, int] = (1, 12), parallel: bool = True) -> Node:
    """A random tree over ``names`` for differential tests (the core's maker, :func:`llmgpbt.bt.random_tokens`).

    Its size is drawn in ``nodes`` (inclusive); with ``parallel`` some
    sequences become Parallels.  ``rng`` is a ``random.Random`` or a numpy
    ``Generator``.
    """
    lo, hi = nodes
    n = lo + int(float(rng.random()) * (hi - lo + 1))
    return from_tokens(random_tokens(n, split_leaves(names), rng, p_parallel=0.3 if parallel else 0.0))
