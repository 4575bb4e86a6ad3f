"""The world adapter scores exactly like llmgpbt.fitness, and is picklable."""

import pickle
import random

import pytest

from llmgpbt.fitness import score_episode
from llmgpbt.gp import random_population
from llmgpbt.pipeline import WorldFitness


@pytest.mark.parametrize("scenario", [1, 2])
def test_fast_score_is_bit_identical_to_the_full_scoring(scenario):
    f = WorldFitness("office", {"scenario": scenario, "profile": "stochastic-2"})
    rng = random.Random(scenario)
    trees = random_population(150, 6, f.nodes, rng)

    def full(t, s):
        return score_episode(f.world.run_seeded(t, s), len(t) - t.count(")"), f.weights)[0]

    assert all(f(t, s) == full(t, s) for t in trees for s in (1, 99))


def test_pickles_and_rebuilds_world():
    f = WorldFitness("office", {"scenario": 1})
    g = pickle.loads(pickle.dumps(f))
    tree = tuple("f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )".split())
    assert g(tree, 5) == f(tree, 5) and -15.1 < f(tree, 5) < -14.9
