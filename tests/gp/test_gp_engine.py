"""The GP engine: reproducibility (serial / parallel), cache and episodes, records, resume, parameters."""

import json
import random

import pytest

from _toy import NODES, Counting, Dies, toy_fitness
from llmgpbt import ConfigError
from llmgpbt.gp import GPParams, NodeSet, ProcessPoolMap, RunOptions, evolve, tree_seed

nodes = NodeSet(*NODES)
SMALL = GPParams(population=12, generations=15)


def strip(records):
    return [{k: v for k, v in r.items() if k != "seconds"} for r in records]


def run(seed=3, params=SMALL, map=None, **kw):
    return evolve(None, toy_fitness, params=params, rng=seed, nodes=nodes, map=map, run=RunOptions(**kw))


def test_seeded_runs_reproducible_and_seed_matters():
    a, b, c = run(3), run(3), run(4)
    assert strip(a.records) == strip(b.records) and a.population == b.population
    assert strip(a.records) != strip(c.records)
    assert a.generations == 15 and len(a.records) == 16
    assert a.best_fitness == max(a.fitness)


def test_rng_object_equals_int_seed():
    assert strip(run(random.Random(7)).records) == strip(run(7).records)


def test_best_never_gets_worse():
    best = [r["best_fitness"] for r in run(1, GPParams(population=10, generations=40)).records]
    assert best == sorted(best)


def test_serial_and_process_pool_identical():
    params = GPParams(population=10, generations=8, episodes_per_tree=2)
    serial = run(5, params)
    with ProcessPoolMap(2) as pool:
        par = run(5, params, map=pool)
    assert strip(serial.records) == strip(par.records)
    assert serial.population == par.population and serial.fitness == par.fitness


def test_cache_and_episode_counting():
    ev = Counting()
    res = evolve(None, ev, params=SMALL, rng=2, nodes=nodes)
    trees = [t for t, _ in ev.calls]
    assert len(trees) == len(set(trees)) == res.episodes == res.distinct_trees  # each tree simulated once
    base = ev.calls[0][1] ^ ev.calls[0][1]  # seeds come from tree_seed(base, tree): same tree, same seed
    assert len({s for _, s in ev.calls}) == len(ev.calls) + base


def test_seeds_are_pure_functions_of_tree():
    assert tree_seed(1, ("a",), 0) == tree_seed(1, ("a",), 0)
    assert len({tree_seed(1, ("a",), 0), tree_seed(2, ("a",), 0), tree_seed(1, ("b",), 0), tree_seed(1, ("a",), 1)}) == 4


def test_episodes_per_tree():
    ev = Counting()
    res = evolve(None, ev, params=GPParams(population=8, generations=5, episodes_per_tree=3), rng=2, nodes=nodes)
    assert res.episodes == len(ev.calls) == 3 * res.distinct_trees
    seeds = {}
    for t, s in ev.calls:
        seeds.setdefault(t, set()).add(s)
    assert all(len(v) == 3 for v in seeds.values())


def test_unseeded_evaluate():
    res = evolve(None, lambda t: -len(t), params=GPParams(population=6, generations=3), rng=1, nodes=nodes,
                 run=RunOptions(seeded=False))
    assert res.best_fitness == max(res.fitness)


def test_initial_population_used_and_filled():
    init = [tuple("s( a b )".split()), tuple("f( x? c )".split())]
    res = evolve(init, toy_fitness, params=GPParams(population=6, generations=0), rng=1, nodes=nodes)
    assert set(init) <= set(res.population) and len(res.population) == 6
    with pytest.raises(ConfigError, match="not valid"):
        evolve([("s(", "x?", ")")], toy_fitness, params=GPParams(population=6, generations=1), rng=1, nodes=nodes)


def test_early_stops():
    res = run(1, GPParams(population=10, generations=500, target=-1.0))
    assert res.stopped == "target" and res.best_fitness >= -1.0 and res.generations < 500
    res = run(1, GPParams(population=10, generations=500, patience=5))
    assert res.stopped == "patience" and res.generations < 500


def test_published_mutation_parent_rule_differs():
    a = run(3, GPParams(population=12, generations=10))
    b = run(3, GPParams(population=12, generations=10, mutation_parents="published"))
    assert strip(a.records) != strip(b.records)


@pytest.mark.parametrize("kw", [
    {"crossover": 1.5}, {"mutation": -0.1}, {"elitism": 2}, {"population": 1}, {"p_change": 0.5},
    {"generations": -1}, {"attempts": 0}, {"episodes_per_tree": 0}, {"crossover": 0.6, "mutation": 0.6},
    {"mutation_parents": "sloppy"}, {"population": 2.5}, {"patience": 0}, {"elitism": 1.0},
])
def test_bad_parameters(kw):
    with pytest.raises(ConfigError):
        GPParams(**kw)


def test_bad_calls_fail_before_work():
    ev = Counting()
    with pytest.raises(ConfigError):
        evolve(None, ev, params=SMALL, rng=None, nodes=nodes)
    with pytest.raises(ConfigError):
        evolve(None, ev, params=SMALL, rng=1, nodes=nodes, run=RunOptions(checkpoint_every=5))  # no out
    with pytest.raises(ConfigError):
        evolve(None, ev, params=SMALL, rng=1)  # no node set for random trees
    assert ev.calls == []


def test_records_written(tmp_path):
    res = run(3, out=str(tmp_path))
    lines = (tmp_path / "records.jsonl").read_text().splitlines()
    assert [json.loads(x) for x in lines] == res.records
    csv_rows = (tmp_path / "records.csv").read_text().splitlines()
    assert csv_rows[0].split(",")[:4] == ["generation", "episodes", "best_fitness", "mean_fitness"]
    assert len(csv_rows) == len(res.records) + 1
    assert (tmp_path / "curve.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "settings.json").read_text())["seed"] == 3
    pop = json.loads((tmp_path / "population.json").read_text())
    assert [p["fitness"] for p in pop] == res.fitness


def test_resume_after_crash_gives_uninterrupted_result(tmp_path):
    params = GPParams(population=12, generations=30)
    whole = run(9, params)
    with pytest.raises(KeyboardInterrupt):
        evolve(None, Dies(250), params=params, rng=9, nodes=nodes, run=RunOptions(out=str(tmp_path), checkpoint_every=4))
    state_gen = json.loads((tmp_path / "records.jsonl").read_text().splitlines()[-1])["generation"]
    assert 0 < state_gen < 30
    again = evolve(None, toy_fitness, params=params, rng=9, nodes=nodes,
                   run=RunOptions(out=str(tmp_path), checkpoint_every=4, resume=True))
    assert strip(again.records) == strip(whole.records)
    assert again.population == whole.population and again.episodes == whole.episodes
    lines = [json.loads(x) for x in (tmp_path / "records.jsonl").read_text().splitlines()]
    assert strip(lines) == strip(whole.records)  # the file was cut back to the checkpoint, no duplicates
    with pytest.raises(ConfigError, match="other settings"):
        evolve(None, toy_fitness, params=GPParams(population=12, generations=31), rng=9, nodes=nodes,
               run=RunOptions(out=str(tmp_path), checkpoint_every=4, resume=True))


def test_budget_is_never_exceeded_and_the_run_says_why_it_stopped():
    whole = run(3, GPParams(population=12, generations=40))
    budget = whole.records[10]["episodes"] + 5
    res = run(3, GPParams(population=12, generations=40), budget=budget)
    assert res.stopped == "budget" and res.episodes <= budget
    assert strip(res.records) == strip(whole.records[:len(res.records)])  # the same run, cut short
    assert res.generations == len(res.records) - 1 < 40
    with pytest.raises(ConfigError, match="budget 5 episodes is less than the 12"):
        run(3, GPParams(population=12, generations=40), budget=5)
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ConfigError, match="budget"):
            run(3, budget=bad)


def test_result_fields_of_the_paper_method():
    res = run(3)
    assert res.method == "paper" and res.best_episodes == 1 and res.best_std == 0.0
    first = next(r for r in res.records if r["best_fitness"] == res.best_fitness)
    assert res.episodes_to_best == first["episodes"]
    res = run(3, GPParams(population=8, generations=5, episodes_per_tree=3))
    assert res.best_episodes == 3 and res.best_std > 0.0


def test_run_options_are_checked():
    with pytest.raises(ConfigError, match="choose one"):
        run(3, out="x", resume=True, force=True)
    with pytest.raises(ConfigError, match="RunOptions"):
        evolve(None, toy_fitness, params=SMALL, rng=1, nodes=nodes, run={"out": "x"})


def test_resume_with_several_episodes_per_tree(tmp_path):
    params = GPParams(population=8, generations=12, episodes_per_tree=2)
    whole = run(4, params)
    with pytest.raises(KeyboardInterrupt):
        evolve(None, Dies(200), params=params, rng=4, nodes=nodes, run=RunOptions(out=str(tmp_path), checkpoint_every=3))
    again = run(4, params, out=str(tmp_path), checkpoint_every=3, resume=True)
    assert strip(again.records) == strip(whole.records) and again.episodes == whole.episodes
    assert again.best_std == whole.best_std > 0.0


def test_resume_keeps_the_values_given_by_the_caller(tmp_path):
    # values the engine cannot recompute (e.g. the LLM filter's, from other episodes) survive a resume
    init = [tuple("s( a b )".split()), tuple("f( x? c )".split())]
    known = {init[0]: 5.0, init[1]: -2.0}
    params = GPParams(population=8, generations=20)
    whole = evolve(init, toy_fitness, params=params, rng=6, nodes=nodes, run=RunOptions(evaluated=known))
    with pytest.raises(KeyboardInterrupt):
        evolve(init, Dies(150), params=params, rng=6, nodes=nodes,
               run=RunOptions(out=str(tmp_path), checkpoint_every=3, evaluated=known))
    again = evolve(init, toy_fitness, params=params, rng=6, nodes=nodes,
                   run=RunOptions(out=str(tmp_path), checkpoint_every=3, evaluated=known, resume=True))
    assert strip(again.records) == strip(whole.records) and again.episodes == whole.episodes
    assert whole.initial_fitness[:2] == [5.0, -2.0] and again.best_fitness == whole.best_fitness
