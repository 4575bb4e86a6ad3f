"""py_trees 2.x export: a tree as py_trees behaviours bound to a world's leaves.

* ``Sequence`` -> ``py_trees.composites.Sequence(memory=False)``,
  ``Fallback`` -> ``py_trees.composites.Selector(memory=False)`` (reactive);
* ``Parallel(z)`` with ``z == n`` -> ``py_trees.composites.Parallel`` with
  ``ParallelPolicy.SuccessOnAll(synchronise=False)``; otherwise
  :class:`ThresholdParallel` (py_trees' own policies fail as soon as one child
  fails, the method's parallel fails only when more than n - z fail);
* leaves: :class:`LeafCondition` / :class:`LeafAction` wrapping the world's
  :class:`llmgpbt.bt.Leaves` hooks; ``LeafAction`` keeps the benchmark's
  private result (reset condition checked in ``initialise``, which py_trees
  calls exactly when the behaviour is not RUNNING).
"""

from __future__ import annotations

from typing import Sequence as Seq

from .._errors import ConfigError
from ..bt import Action, Condition, Fallback, KeptAction, Leaves, Node, Sequence, Status

__all__ = ["LeafAction", "LeafCondition", "ThresholdParallel", "to_pytrees", "to_pytrees_source", "PyTreesRunner"]


def _py_trees():
    try:
        import py_trees
    except ImportError:  # pragma: no cover
        raise ConfigError("the py_trees export needs `py_trees` (pip install 'py_trees>=2.2,<3')") from None
    return py_trees


_pt = _py_trees()
_S = _pt.common.Status


class LeafCondition(_pt.behaviour.Behaviour):
    """A condition skill: SUCCESS or FAILURE at once."""

    def __init__(self, name: str, leaves: Leaves) -> None:
        super().__init__(name=name)
        self._check = leaves.condition(name)

    def update(self):
        return _S.SUCCESS if self._check() else _S.FAILURE


_TO_PYTREES = {Status.SUCCESS: _S.SUCCESS, Status.FAILURE: _S.FAILURE, Status.RUNNING: _S.RUNNING}


class LeafAction(_pt.behaviour.Behaviour):
    """An action skill with the benchmark's two-tick protocol and kept result (:class:`llmgpbt.bt.KeptAction`)."""

    def __init__(self, name: str, leaves: Leaves) -> None:
        super().__init__(name=name)
        self._kept = KeptAction(leaves.action(name))

    def initialise(self) -> None:  # py_trees calls it exactly when the behaviour is ticked while not RUNNING
        self._kept.restart()

    def update(self):
        return _TO_PYTREES[self._kept.step()]


class ThresholdParallel(_pt.composites.Composite):
    """Ticks every child every tick; SUCCESS when ``threshold`` succeed, FAILURE when more than n - threshold fail."""

    def __init__(self, name: str, threshold: int, children=None) -> None:
        super().__init__(name, children)
        self.threshold = threshold

    def tick(self):
        if self.status != _S.RUNNING:
            self.current_child = None
            self.initialise()
        for child in self.children:
            yield from child.tick()
        ok = sum(c.status == _S.SUCCESS for c in self.children)
        failed = sum(c.status == _S.FAILURE for c in self.children)
        if ok >= self.threshold:
            new = _S.SUCCESS
        elif failed > len(self.children) - self.threshold:
            new = _S.FAILURE
        else:
            new = _S.RUNNING
        if new != _S.RUNNING:
            for c in self.children:
                if c.status == _S.RUNNING:
                    c.stop(_S.INVALID)
            self.stop(new)
        self.status = new
        yield self


def to_pytrees(tree: "Node | str | Seq[str]", leaves: Leaves):
    """The tree as a py_trees behaviour (the root), its leaves bound to ``leaves``."""
    from ._btcpp import as_node

    def build(n: Node):
        if isinstance(n, Condition):
            return LeafCondition(n.name, leaves)
        if isinstance(n, Action):
            return LeafAction(n.name, leaves)
        kids = [build(c) for c in n.children]
        if isinstance(n, Sequence):
            return _pt.composites.Sequence(name="->", memory=False, children=kids)
        if isinstance(n, Fallback):
            return _pt.composites.Selector(name="?", memory=False, children=kids)
        if n.threshold == len(kids):
            return _pt.composites.Parallel(name=f"=>{n.threshold}", children=kids,
                                           policy=_pt.common.ParallelPolicy.SuccessOnAll(synchronise=False))
        return ThresholdParallel(f"=>{n.threshold}", n.threshold, kids)

    return build(as_node(tree))


#: deepest tree written as py_trees source: each level nests two brackets, and Python's parser allows 200
MAX_SOURCE_DEPTH = 90


def to_pytrees_source(tree: "Node | str | Seq[str]") -> str:
    """Python source defining ``create_tree(leaves)`` that builds the tree with py_trees.

    The source nests one call per level, so trees deeper than
    :data:`MAX_SOURCE_DEPTH` are refused with a :class:`ConfigError`.
    """
    from ._btcpp import as_node
    from ..bt import depth, to_compact

    node = as_node(tree)
    levels = depth(node)
    if levels > MAX_SOURCE_DEPTH:
        raise ConfigError(f"the tree has {levels} levels: py_trees source nests one call per level and Python "
                          f"reads at most {MAX_SOURCE_DEPTH} here; export it as btcpp or json instead")
    lines: list[str] = []

    def emit(n: Node, ind: int) -> None:
        pad = "    " * ind
        if isinstance(n, Condition):
            lines.append(f"{pad}LeafCondition({n.name!r}, leaves),")
            return
        if isinstance(n, Action):
            lines.append(f"{pad}LeafAction({n.name!r}, leaves),")
            return
        if isinstance(n, Sequence):
            lines.append(f'{pad}py_trees.composites.Sequence(name="->", memory=False, children=[')
        elif isinstance(n, Fallback):
            lines.append(f'{pad}py_trees.composites.Selector(name="?", memory=False, children=[')
        elif n.threshold == len(n.children):
            lines.append(f'{pad}py_trees.composites.Parallel(name="=>{n.threshold}", '
                         "policy=py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=False), children=[")
        else:
            lines.append(f'{pad}ThresholdParallel("=>{n.threshold}", {n.threshold}, children=[')
        for c in n.children:
            emit(c, ind + 1)
        lines.append(f"{pad}]),")

    emit(node, 2)
    body = "\n".join(lines).rstrip(",")
    return (
        f'"""py_trees 2.x tree generated by llmgpbt:\n\n    {to_compact(node)}\n"""\n\n'
        "import py_trees\n\n"
        "from llmgpbt.export import LeafAction, LeafCondition, ThresholdParallel\n\n\n"
        "def create_tree(leaves):\n"
        '    """The root behaviour; ``leaves`` binds skill names (llmgpbt.bt.Leaves: .condition(name), .action(name))."""\n'
        "    return (\n"
        f"{body}\n"
        "    )\n"
    )


class PyTreesRunner:
    """Tick a py_trees export of ``tree`` bound to ``leaves``; ``tick()`` returns an llmgpbt Status."""

    def __init__(self, tree: "Node | str | Seq[str]", leaves: Leaves) -> None:
        self.root = to_pytrees(tree, leaves)

    def tick(self) -> Status:
        self.root.tick_once()
        s = self.root.status
        return {_S.SUCCESS: Status.SUCCESS, _S.FAILURE: Status.FAILURE, _S.RUNNING: Status.RUNNING}.get(
            s, Status.INVALID)
