"""The exported XML runs in the real BehaviorTree.CPP and ticks like llmgpbt's engine (docs/export.md)."""

import glob
import json
import re

import numpy as np
import pytest

bt = pytest.importorskip("behaviortreepy", reason="behaviortreepy has wheels for Linux x86_64 only")

from llmgpbt.bt import Parallel, parse, parse_tokens, tokenize, walk  # noqa: E402
from llmgpbt.export import BtcppTree, compare_with_engine, random_tree, run_engine_episode  # noqa: E402
from llmgpbt.world.office import office_catalogue  # noqa: E402
from llmgpbt.world.office._geometry import CUBE_SPAWNS, PROFILES  # noqa: E402
from llmgpbt.world.office._reference import OfficeState  # noqa: E402
from llmgpbt.world.office._stream import SplitMix64  # noqa: E402

#: a recorded LLM answer that completes scenario 1
OPTIMUM = "s( f( have_block? s( localise tuck up move_pick0 down pick ) ) up move_place down place )"


def office(profile="deterministic", seed=0, cubes=CUBE_SPAWNS[:1]):
    return lambda: OfficeState(cubes, PROFILES[profile], SplitMix64(seed).random)


def test_office_tree_completes_in_btcpp():
    state = office()()
    trace = run_engine_episode(OPTIMUM, state, engine="btcpp")
    assert state.task_done() and trace.terms["cube_goal_dist"] == 0
    assert "<ReactiveSequence>" in BtcppTree(OPTIMUM, office()()).xml


@pytest.mark.parametrize("profile", ["deterministic", "stochastic-3"])
def test_recorded_llm_trees_agree(profile):
    files = sorted(glob.glob("/work/shared/data/llm-responses/*.json"))
    if not files:
        pytest.skip("shared recorded LLM answers not available")
    cubes = {1: CUBE_SPAWNS[:1], 2: CUBE_SPAWNS[1:2]}
    n = 0
    for f in files:
        d = json.load(open(f))
        for r in d["responses"][:15]:
            m = re.search(r"\[.*\]", r, re.S)
            node = parse_tokens(tokenize(m.group(0) if m else r))
            c = compare_with_engine(node, office(profile, n, cubes[d["scenario"]]))
            assert c.same, (node, c.first_difference)
            n += 1
    assert n >= 40


@pytest.mark.parametrize("profile", ["deterministic", "stochastic-2"])
def test_random_trees_without_parallel_agree(profile):
    rng = np.random.default_rng(3)
    names = office_catalogue(1, "noise7").names
    for i in range(150):
        node = random_tree(rng, names, parallel=False)
        assert compare_with_engine(node, office(profile, i)).same, node


def test_documented_parallel_difference():
    # BT.CPP's Parallel returns as soon as success_count is reached: `pick` is halted, not executed
    c = compare_with_engine(parse("p1( down pick )"), office())
    assert c.first_difference is None and not c.same
    assert c.reference.terms["elapsed"] > c.other.terms["elapsed"]


def test_native_binding_differs_on_stale_results():
    # a plain StatefulActionNode runs `localise` again on every tick: the sequence never gets past `up`
    c = compare_with_engine(parse("s( localise up move_pick0 )"), office(), mode="native")
    assert not c.same


def test_random_trees_with_parallel_mostly_agree():
    rng = np.random.default_rng(5)
    names = office_catalogue(1, "minimal").names
    same = total = 0
    for i in range(100):
        node = random_tree(rng, names)
        if not any(isinstance(n, Parallel) for n in walk(node)):
            assert compare_with_engine(node, office(seed=i)).same
            continue
        total += 1
        same += compare_with_engine(node, office(seed=i)).same
    assert 0 < same < total
