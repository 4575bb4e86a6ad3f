"""The door world: optimum, stochastic failures, the whole export path."""

import numpy as np
import pytest

from llmgpbt.bt import parse, size, to_tokens
from llmgpbt.fitness import Evaluator
from llmgpbt import UnknownNameError
from llmgpbt.world import make_world

OPT = {1: "f( task_done? s( go_to_door open_door pass_door close_door ) )",
       2: "f( task_done? s( fetch_key go_to_door unlock_door open_door pass_door close_door ) )"}


@pytest.mark.parametrize("scenario", [1, 2])
def test_optimum_completes_and_beats_variants(scenario):
    world = make_world("door", scenario=scenario)
    ev = Evaluator(world)
    best = ev(to_tokens(parse(OPT[scenario])), np.random.default_rng(0))
    assert best.completed
    worse = ["s( go_to_door open_door pass_door close_door )", "f( task_done? s( go_to_door open_door pass_door ) )"]
    if scenario == 2:
        worse.append(OPT[1])
    for w in worse:
        assert ev(to_tokens(parse(w)), np.random.default_rng(0)).fitness < best.fitness


def test_stochastic_profile_fails_sometimes_and_is_seeded():
    world = make_world("door", scenario=2, profile="hard")
    tokens = to_tokens(parse(OPT[2]))
    runs = [world.run_episode(tokens, np.random.default_rng(s)).runs[0] for s in range(30)]
    assert any(r.terms["failures"] > 0 for r in runs)
    again = world.run_episode(tokens, np.random.default_rng(3)).runs[0]
    assert again == runs[3]


def test_yaml_catalogue_and_options():
    world = make_world("door", scenario=2, skills="all")
    assert world.catalogue["unlock_door"].facts
    assert size(parse(OPT[2])) == 9
    with pytest.raises(UnknownNameError, match="did you mean `stochastic`"):
        make_world("door", profile="stochastc")


def test_door_tree_runs_in_btcpp_and_pytrees():
    from llmgpbt.export import compare_with_engine, from_btcpp_xml, to_btcpp_xml
    world = make_world("door", scenario=2, profile="stochastic")
    node = parse(OPT[2])
    assert from_btcpp_xml(to_btcpp_xml(node, world.catalogue), catalogue=world.catalogue) == node

    def leaves(seed=4):
        def make():
            sim = __import__("copy").copy(world)
            sim.rng = np.random.default_rng(seed)
            sim.reset(sim.rng)
            return sim
        return make

    for engine in ("pytrees", "btcpp"):
        if engine == "btcpp":
            pytest.importorskip("behaviortreepy")
        for seed in range(5):
            assert compare_with_engine(node, leaves(seed), engine=engine).same
