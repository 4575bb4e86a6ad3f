"""The published reference points (docs/specs.md, "Reference points") and world rules."""

import numpy as np
import pytest

from llmgpbt import ConfigError, UnknownNameError
from llmgpbt.fitness import Evaluator, Weights
from llmgpbt.world import make_world
from llmgpbt.world.office import OfficeWorld, parse_profile

S1 = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )".split()


@pytest.fixture(params=["python", "auto"])
def engine(request):
    return request.param


def fitness(tokens, engine, seed=0, **opts):
    world = OfficeWorld(engine=engine, **opts)
    return Evaluator(world)(tokens, np.random.default_rng(seed))


def test_optimal_tree_scores_about_minus_15(engine):
    for seed in range(5):
        r = fitness(S1, engine, seed)
        assert r.completed
        assert -15.1 < r.fitness < -14.9


def test_without_guard_completes_but_scores_about_minus_98(engine):
    r = fitness(S1[2:-1], engine)
    assert r.completed
    assert -99.5 < r.fitness < -97


def test_never_moving_scores_below_minus_700(engine):
    r = fitness("s( localise up down tuck pick place )".split(), engine)
    assert not r.completed and r.fitness < -700


def test_same_seed_same_episode(engine):
    w = OfficeWorld(profile="stochastic-3", engine=engine)
    a = w.run_episode(S1, np.random.default_rng(7))
    b = w.run_episode(S1, np.random.default_rng(7))
    assert a == b


def test_scenario_two_runs_three_placements(engine):
    r = OfficeWorld(scenario=2, engine=engine).run_seeded(S1, 1)
    assert len(r.runs) == 3
    assert r.runs[0].completed and not r.completed  # only the cube at A is found


def test_stochastic_profile_sometimes_fails(engine):
    ev = Evaluator(OfficeWorld(profile="stochastic-3", engine=engine))
    rng = np.random.default_rng(3)
    done = [ev(S1, rng).completed for _ in range(40)]
    assert 0 < sum(done) < 40


def test_profiles_and_errors():
    assert parse_profile("custom:p_drop=0.05,p_lost=0.1")[0] == "stochastic-1"
    with pytest.raises(UnknownNameError, match="did you mean `stochastic-2`"):
        make_world("office", profile="stochastic2")
    with pytest.raises(ConfigError, match="within"):
        parse_profile("custom:p_pick=2")
    with pytest.raises(ConfigError, match="scenario"):
        make_world("office", scenario=4)
    with pytest.raises(UnknownNameError, match="did you mean `office`"):
        make_world("ofice")


def test_weights_are_configurable():
    w = OfficeWorld()
    heavy = Evaluator(w, Weights.of(w, nodes=1.0))(S1, np.random.default_rng(0))
    base = Evaluator(w)(S1, np.random.default_rng(0))
    assert heavy.fitness == pytest.approx(base.fitness - 7.0)
    assert heavy.costs["nodes"] == 14.0
    with pytest.raises(ConfigError, match="unknown fitness weight"):
        Weights.of(w, speed=1)


def test_skill_sets():
    assert len(OfficeWorld(skills="noise7").catalogue) == len(OfficeWorld().catalogue) + 7
    assert len(OfficeWorld(skills="noise14").catalogue) == len(OfficeWorld().catalogue) + 14
    assert "move_pick_s" in OfficeWorld(skills="safe").catalogue
    with pytest.raises(UnknownNameError, match="did you mean `noise7`"):
        OfficeWorld(skills="noise8")


def test_mid_execution_flags_block_head_resets():
    """An arm skill / pick interrupted while RUNNING leaves *manipulating* up: `up` then keeps its old result."""
    from llmgpbt.world.office._geometry import PROFILES
    from llmgpbt.world.office._reference import OfficeState

    s = OfficeState([(-1.13053, -6.65365, 0.8625)], PROFILES["deterministic"], lambda: 0.5)
    up, pick, tuck, move = s.action("up"), s.action("pick"), s.action("tuck"), s.action("move_place")
    assert up.reset()  # head Down, no flag: `up` would start again
    pick.start()  # pick goes RUNNING ... and is interrupted: the flag stays up
    assert s.manipulating and not up.reset()
    tuck.execute()  # any skill of the group executing lowers it
    assert not s.manipulating and up.reset()
    s.head = "Up"
    down = s.action("down")
    move.start()
    assert s.moving and not down.reset()
    move.execute()
    assert not s.moving and down.reset()


def test_pick_marks_the_table_visited_even_when_it_fails():
    from llmgpbt.bt import TickEngine, run_ticks
    from llmgpbt.world.office._geometry import PROFILES
    from llmgpbt.world.office._reference import OfficeState
    from llmgpbt.world.office._stream import SplitMix64

    s = OfficeState([(-1.13053, -6.65365, 0.8625)], PROFILES["deterministic"], SplitMix64(0).random)
    run_ticks(TickEngine("s( localise up tuck move_pick1 down pick )".split(), s))
    assert s.visited == [False, True, False]  # the cube is at table 0: the pick at table 1 failed
    assert s.holding < 0
