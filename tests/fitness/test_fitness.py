"""Fitness: weights, the cost terms, the evaluator and its fast seeded path agree."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import llmgpbt.world
from llmgpbt import ConfigError
from llmgpbt.bt import tokenize
from llmgpbt.fitness import Evaluator, FitnessResult, Weights, cost_of_run, episode_fitness, score_episode
from llmgpbt.world import EpisodeResult, Run, make_world

S1 = tokenize("f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )")
DOOR = tokenize("f( task_done? s( fetch_key go_to_door unlock_door open_door pass_door close_door ) )")
TEA = str(Path(llmgpbt.world.__file__).with_name("examples") / "tea.yaml")
TEA_TREE = tokenize("s( fill_kettle switch_on wait_boil pour_tea )")


def test_weights_of_the_world_and_overrides():
    office = make_world("office")
    w = Weights.of(office)
    assert w.nodes == 0.5 and w.terms["cube_goal_dist"] == (10.0, 2) and w.incomplete == 300.0
    assert dict(w.incomplete_rewards) == {"cubes_placed": -100.0, "holding": -50.0}
    heavy = Weights.of(office, nodes=1, elapsed=0.2, incomplete=10, holding=-5)
    assert (heavy.nodes, heavy.terms["elapsed"], heavy.incomplete, heavy.incomplete_rewards["holding"]) == (
        1.0, (0.2, 1), 10.0, -5.0)
    assert w.terms["elapsed"] == (0.1, 1)  # the world's defaults are not changed by an override
    with pytest.raises(ConfigError, match="unknown fitness weight 'speed'; known: nodes, incomplete"):
        Weights.of(office, speed=1)
    assert Weights.of(make_world("door")).to_dict()["terms"]["goal_dist"] == [10.0, 2]


def test_cost_of_run_terms():
    w = Weights.of(make_world("office"))
    terms = {"cube_goal_dist": 2.0, "loc_error": 0.5, "robot_cube_dist": 1.0, "elapsed": 100.0, "failure_pb": 0.3,
             "cubes_placed": 1.0, "holding": 1.0}
    costs = cost_of_run(terms, False, 7, w)
    assert costs == {"nodes": 3.5, "cube_goal_dist": 40.0, "loc_error": 0.25, "robot_cube_dist": 2.0,
                     "elapsed": 10.0, "failure_pb": 0.0, "incomplete": 300.0, "cubes_placed": -100.0,
                     "holding": -50.0}
    done = cost_of_run(terms, True, 7, w)
    assert "incomplete" not in done and "holding" not in done


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 50), st.floats(0, 5), st.floats(0, 50), st.floats(0, 500), st.booleans()),
                min_size=1, max_size=3),
       st.integers(1, 40))
def test_the_fitness_is_minus_the_mean_of_the_summed_costs(runs, n_nodes):
    w = Weights.of(make_world("office"))
    result = EpisodeResult(tuple(
        Run({"cube_goal_dist": g, "loc_error": e, "robot_cube_dist": r, "elapsed": t, "failure_pb": 0.0,
             "cubes_placed": 0.0, "holding": 0.0}, done, 10) for g, e, r, t, done in runs))
    fitness = episode_fitness(result, n_nodes, w)
    expected = -sum(sum(cost_of_run(r.terms, r.completed, n_nodes, w).values()) for r in result.runs) / len(runs)
    assert fitness == pytest.approx(expected, rel=1e-12, abs=1e-9)
    f, completed, costs, _terms = score_episode(result, n_nodes, w)
    assert f == fitness and completed == all(r[4] for r in runs)
    assert -sum(costs.values()) == pytest.approx(fitness, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("name, options, tokens", [
    ("door", {"scenario": 2, "profile": "hard"}, DOOR),
    (TEA, {}, TEA_TREE),
])
def test_score_equals_the_evaluator_for_any_world(name, options, tokens):
    world = make_world(name, **options)
    for episodes in (1, 4):
        ev = Evaluator(world, episodes=episodes)
        for seed in range(6):
            res = ev(tokens, np.random.default_rng(seed))
            assert ev.score(tokens, seed) == (res.fitness, res.completed)


def test_score_is_the_office_worlds_seeded_episode():
    from llmgpbt.world.office._stream import episode_seed

    world = make_world("office", profile="stochastic-2")
    ev = Evaluator(world)
    for seed in range(10):
        rng = np.random.default_rng(seed)
        res = ev(S1, np.random.default_rng(seed))
        assert ev.score(S1, episode_seed(rng)) == (res.fitness, res.completed)
    many = Evaluator(world, episodes=5)
    res = many(S1, np.random.default_rng(3))
    assert many.score(S1, 3) == (res.fitness, res.completed)


def test_several_episodes_are_averaged():
    world = make_world("office", profile="stochastic-3")
    one = Evaluator(world)
    rng = np.random.default_rng(11)
    singles = [one(S1, rng) for _ in range(30)]
    res = Evaluator(world, episodes=30)(S1, np.random.default_rng(11))
    assert isinstance(res, FitnessResult) and res.episodes == 30
    fits = [s.fitness for s in singles]
    assert res.fitness == pytest.approx(sum(fits) / 30)
    assert res.fitness_std == pytest.approx(float(np.std(fits)))
    assert res.completed_rate == pytest.approx(sum(s.completed for s in singles) / 30)
    assert res.completed == (res.completed_rate == 1.0)
    assert 0 < res.completed_rate < 1  # the hard profile fails sometimes
    d = res.to_dict()
    assert d["episodes"] == 30 and math.isfinite(d["fitness"])


def test_episodes_must_be_positive():
    with pytest.raises(ConfigError, match="at least 1"):
        Evaluator(make_world("door"), episodes=0)
