"""py_trees 2.x export: ticked like llmgpbt's engine."""

import numpy as np
import pytest

pytest.importorskip("py_trees")
import py_trees  # noqa: E402

from llmgpbt.export import compare_with_engine, run_engine_episode, random_tree, to_pytrees, to_pytrees_source  # noqa: E402
from llmgpbt.world.office import office_catalogue  # noqa: E402
from llmgpbt.world.office._geometry import CUBE_SPAWNS, PROFILES  # noqa: E402
from llmgpbt.world.office._reference import OfficeState  # noqa: E402
from llmgpbt.world.office._stream import SplitMix64  # noqa: E402

#: a recorded LLM answer that completes scenario 1
OPTIMUM = "s( f( have_block? s( localise tuck up move_pick0 down pick ) ) up move_place down place )"


def office(profile="deterministic", seed=0):
    return lambda: OfficeState(CUBE_SPAWNS[:1], PROFILES[profile], SplitMix64(seed).random)


def test_structure():
    root = to_pytrees("f( a? s( b p1( c d ) p2( c d ) ) )", _Dummy())
    assert isinstance(root, py_trees.composites.Selector) and root.memory is False
    seq = root.children[1]
    assert isinstance(seq, py_trees.composites.Sequence) and seq.memory is False
    assert isinstance(seq.children[2], py_trees.composites.Parallel)


class _Dummy:
    def condition(self, name):
        return lambda: False

    def action(self, name):
        from llmgpbt.bt import ActionHooks
        return ActionHooks(reset=lambda: True, execute=lambda: True)


def test_optimum_completes():
    state = office()()
    run_engine_episode(OPTIMUM, state, engine="pytrees")
    assert state.task_done()


@pytest.mark.parametrize("profile", ["deterministic", "stochastic-3"])
def test_random_trees_agree_with_engine(profile):
    rng = np.random.default_rng(11)
    names = office_catalogue(1, "noise7").names
    for i in range(150):
        node = random_tree(rng, names)
        assert compare_with_engine(node, office(profile, i), engine="pytrees").same, node


def test_generated_source_builds_the_same_tree():
    src = to_pytrees_source(OPTIMUM)
    ns: dict = {}
    exec(compile(src, "<generated>", "exec"), ns)
    state = office()()
    root = ns["create_tree"](state)
    status = None
    while status != py_trees.common.Status.SUCCESS:
        root.tick_once()
        status = root.status
    assert state.task_done()
