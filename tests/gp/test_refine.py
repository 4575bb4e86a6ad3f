"""The refinement search: reproducible serial and parallel, resumable, budget, cache, noise, parameters."""

import json
import math
import random

import pytest
from _toy import NODES, Counting, toy_fitness

from llmgpbt._errors import ConfigError
from llmgpbt.gp._refine import _check_state
from llmgpbt.gp import GPResult, NodeSet, ProcessPoolMap, RefineParams, RunOptions, random_population, refine

TOY = NodeSet(*NODES)
SMALL = RefineParams(budget=600, population=6)


def noisy_fitness(tokens, seed):
    """The toy fitness plus heavy episode noise: one episode in four fails badly."""
    base = toy_fitness(tokens, seed)
    r = random.Random(seed)
    return base - (40.0 if r.random() < 0.25 else 0.0) + r.gauss(0, 0.5)


def _same(a: GPResult, b: GPResult) -> None:
    assert a.best_tree == b.best_tree and a.best_fitness == b.best_fitness
    assert a.episodes == b.episodes and a.generations == b.generations
    assert [dict(r, seconds=0) for r in a.records] == [dict(r, seconds=0) for r in b.records]
    assert a.population == b.population and a.fitness == b.fitness


def test_seeded_runs_are_reproducible_and_seeds_differ():
    a = refine(None, toy_fitness, params=SMALL, rng=5, nodes=TOY)
    b = refine(None, toy_fitness, params=SMALL, rng=5, nodes=TOY)
    _same(a, b)
    c = refine(None, toy_fitness, params=SMALL, rng=6, nodes=TOY)
    assert [r["best_tree"] for r in c.records] != [r["best_tree"] for r in a.records]
    assert a.method == "refine" and a.best_episodes == len(a.best_tree) * 0 + a.best_episodes >= 1


def test_result_fields_and_records():
    res = refine(None, toy_fitness, params=SMALL, rng=1, nodes=TOY)
    assert TOY.is_valid(res.best_tree)
    assert res.stopped in ("budget", "converged", "target")
    assert 0 < res.episodes_to_best <= res.episodes
    assert res.records[0]["generation"] == 0 and res.records[-1]["generation"] == res.generations
    for key in ("generation", "episodes", "best_fitness", "mean_fitness", "seconds", "best_tree"):
        assert key in res.records[0]
    episodes = [r["episodes"] for r in res.records]
    assert episodes == sorted(episodes)
    assert res.best_fitness == max(res.fitness) or res.best_tree in res.population
    assert res.best_fitness > max(res.initial_fitness)  # the toy landscape always has a better tree
    json.dumps(res.records)


def test_parallel_map_gives_the_serial_run():
    params = RefineParams(budget=300, population=6, batch=4)
    serial = refine(None, toy_fitness, params=params, rng=3, nodes=TOY)
    with ProcessPoolMap(2) as pool:
        parallel = refine(None, toy_fitness, params=params, rng=3, nodes=TOY, map=pool)
    _same(serial, parallel)


@pytest.mark.parametrize("budget", [1, 7, 50, 333])
def test_budget_is_honoured_and_every_simulation_counted(budget):
    ev = Counting()
    res = refine(None, ev, params=RefineParams(budget=10_000, population=6), rng=2, nodes=TOY,
                 run=RunOptions(budget=budget))
    assert res.episodes == len(ev.calls) <= budget
    assert res.stopped in ("budget", "converged")
    assert len(set(ev.calls)) == len(ev.calls)  # no episode (tree, seed) is simulated twice


def test_evaluated_trees_are_not_simulated_nor_counted():
    trees = random_population(5, 4, TOY, random.Random(0))
    known = {t: toy_fitness(t, 0) for t in trees}
    ev = Counting()
    res = refine(trees, ev, params=RefineParams(budget=200, population=5, noise="deterministic"), rng=1, nodes=TOY,
                 run=RunOptions(evaluated=known))
    assert not any(t in known for t, _ in ev.calls)
    assert res.episodes == len(ev.calls)
    assert res.initial_fitness == [known[t] for t in trees]


def test_initial_trees_are_completed_with_random_ones():
    ev = Counting()
    seed_tree = ("s(", "a", "b", ")")
    res = refine([seed_tree], ev, params=RefineParams(budget=40, population=4, noise="deterministic"), rng=1,
                 nodes=TOY)
    assert len(res.initial_fitness) == 4
    assert ev.calls[0][0] == seed_tree


class _Stop(Exception):
    pass


def _kill_after(k):
    seen = []

    def progress(rec):
        seen.append(rec["generation"])
        if len(seen) > k:
            raise _Stop()

    return progress


@pytest.mark.parametrize("fitness,noise", [(toy_fitness, "auto"), (noisy_fitness, "stochastic")])
def test_a_killed_run_resumes_to_the_uninterrupted_result(tmp_path, fitness, noise):
    params = RefineParams(budget=900, population=6, noise=noise, final_contenders=3, final_episodes=16)
    whole = refine(None, fitness, params=params, rng=4, nodes=TOY, run=RunOptions(out=str(tmp_path / "a")))
    out = str(tmp_path / "b")
    with pytest.raises(_Stop):
        refine(None, fitness, params=params, rng=4, nodes=TOY,
               run=RunOptions(out=out, checkpoint_every=7, progress=_kill_after(13)))
    resumed = refine(None, fitness, params=params, rng=4, nodes=TOY,
                     run=RunOptions(out=out, checkpoint_every=7, resume=True))
    _same(whole, resumed)
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["method"] == "refine"


def test_resume_refuses_other_settings_and_damaged_checkpoints(tmp_path):
    out = str(tmp_path / "r")
    with pytest.raises(_Stop):
        refine(None, toy_fitness, params=SMALL, rng=4, nodes=TOY,
               run=RunOptions(out=out, checkpoint_every=2, progress=_kill_after(5)))
    with pytest.raises(ConfigError, match="other settings"):
        refine(None, toy_fitness, params=RefineParams(budget=601, population=6), rng=4, nodes=TOY,
               run=RunOptions(out=out, checkpoint_every=2, resume=True))
    path = tmp_path / "r" / "checkpoint.json"
    state = json.loads(path.read_text())
    state["iteration"] += 1
    path.write_text(json.dumps(state))
    with pytest.raises(ConfigError, match="checksum"):  # an edited checkpoint is refused
        refine(None, toy_fitness, params=SMALL, rng=4, nodes=TOY,
               run=RunOptions(out=out, checkpoint_every=2, resume=True))


def test_the_checkpoint_schema_is_checked_field_by_field(tmp_path):
    out = str(tmp_path / "r")
    with pytest.raises(_Stop):
        refine(None, toy_fitness, params=SMALL, rng=4, nodes=TOY,
               run=RunOptions(out=out, checkpoint_every=2, progress=_kill_after(5)))
    good = json.loads((tmp_path / "r" / "checkpoint.json").read_text())
    _check_state(good, "here", TOY)
    for field, bad, match in [("values", None, "values"), ("values", [[]], "values"), ("born", [-1], "born"),
                              ("cur", "s( zz a )", "not a valid tree"), ("phase", "later", "phase"),
                              ("iteration", "x", "iteration"), ("method", "paper", "refinement"),
                              ("trees", [1], "trees"), ("noise_seen", 1, "noise_seen")]:
        state = dict(good, **{field: bad})
        if bad is None:
            del state[field]
        with pytest.raises(ConfigError, match=match):
            _check_state(state, "here", TOY)


def test_a_finished_run_resumes_to_its_result_without_work(tmp_path):
    out = str(tmp_path / "f")
    whole = refine(None, toy_fitness, params=SMALL, rng=4, nodes=TOY, run=RunOptions(out=out, checkpoint_every=5))
    ev = Counting()
    again = refine(None, ev, params=SMALL, rng=4, nodes=TOY, run=RunOptions(out=out, checkpoint_every=5,
                                                                           resume=True))
    _same(whole, again)
    assert ev.calls == [] and again.resumed


def test_stochastic_world_gets_a_final_race_and_a_mean_over_many_episodes():
    params = RefineParams(budget=3000, population=6, final_contenders=4, final_episodes=64)
    res = refine(None, noisy_fitness, params=params, rng=2, nodes=TOY)
    assert res.best_episodes >= 64
    assert res.best_std > 1.0
    # the returned tree's mean is honest: close to the mean of fresh episodes of it
    fresh = [noisy_fitness(res.best_tree, 10**9 + k) for k in range(2000)]
    assert abs(res.best_fitness - math.fsum(fresh) / len(fresh)) < 6.0


def test_deterministic_world_needs_no_final_race():
    res = refine(None, toy_fitness, params=RefineParams(budget=500, population=6), rng=2, nodes=TOY)
    assert res.best_episodes <= 2
    assert max(r["best_episodes"] for r in res.records) <= 2


def test_target_and_convergence_stop_early():
    res = refine(None, toy_fitness, params=RefineParams(budget=5000, population=6, target=-3.0), rng=2, nodes=TOY)
    assert res.stopped == "target" and res.best_fitness >= -3.0
    flat = refine(None, lambda t, s: 0.0, params=RefineParams(budget=50_000, population=4, patience=100), rng=2,
                  nodes=TOY)
    assert flat.stopped == "converged" and flat.episodes < 1000


@pytest.mark.parametrize("bad,match", [
    (dict(budget=0), "budget"), (dict(batch=True), "batch"), (dict(noise="loud"), "noise"),
    (dict(tie=-1), "tie"), (dict(target=float("nan")), "target"), (dict(elite=1), "elite"),
])
def test_bad_parameters_are_clear_errors(bad, match):
    with pytest.raises(ConfigError, match=match):
        RefineParams(**bad)


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ConfigError, match="node set"):
        refine(None, toy_fitness, rng=1)
    with pytest.raises(ConfigError, match="not valid"):
        refine([("a", "b")], toy_fitness, rng=1, nodes=TOY)
    with pytest.raises(ConfigError, match="rng"):
        refine(None, toy_fitness, rng="x", nodes=TOY)
    with pytest.raises(ConfigError, match="out"):
        refine(None, toy_fitness, rng=1, nodes=TOY, run=RunOptions(resume=True))
    with pytest.raises(ConfigError, match="unknown"):
        RefineParams.from_dict({"budgett": 3})
    assert RefineParams.from_dict(RefineParams().to_dict()) == RefineParams()


def test_office_world_a_broken_near_miss_becomes_a_near_optimal_tree():
    from llmgpbt.pipeline import WorldFitness

    fitness = WorldFitness("office", {"scenario": 1})
    # the reference tree with a redundant `up` in the inner sequence and an `up ... down` pair that breaks placing
    near_miss = tuple("f( task_done? s( localise up f( have_block? s( tuck up move_pick0 ) ) down pick up "
                      "move_place down place ) )".split())
    assert fitness(near_miss, 0) < -600
    res = refine([near_miss], fitness, params=RefineParams(budget=3000), rng=0, nodes=fitness.nodes)
    assert res.best_fitness >= -15.11 and res.episodes_to_best <= 1500
    assert fitness.score(res.best_tree, 0)[1]  # it completes the task


def test_the_local_optima_archive_is_checkpointed_and_optional_in_old_checkpoints(tmp_path):
    out = str(tmp_path / "o")
    params = RefineParams(budget=3000, population=6, neutral=0, restarts=0, patience=2000)  # kicks soon
    whole = refine(None, toy_fitness, params=params, rng=2, nodes=TOY)
    with pytest.raises(_Stop):
        refine(None, toy_fitness, params=params, rng=2, nodes=TOY,
               run=RunOptions(out=out, checkpoint_every=3, progress=_kill_after(150)))
    good = json.loads((tmp_path / "o" / "checkpoint.json").read_text())
    assert good["optima"] and all(TOY.is_valid(tuple(x.split())) for x in good["optima"])
    _check_state({k: v for k, v in good.items() if k != "optima"}, "here", TOY)  # written before the archive
    for bad, match in [([1], "optima"), (["s( zz a )"], "not a valid tree")]:
        with pytest.raises(ConfigError, match=match):
            _check_state(dict(good, optima=bad), "here", TOY)
    resumed = refine(None, toy_fitness, params=params, rng=2, nodes=TOY,
                     run=RunOptions(out=out, checkpoint_every=3, resume=True))
    _same(whole, resumed)


@pytest.mark.parametrize("survey", [6, -1, True, 1.5])
def test_survey_must_be_a_neighbourhood_group(survey):
    with pytest.raises(ConfigError, match="survey"):
        RefineParams(survey=survey)


def _search(params, seeds):
    from llmgpbt.gp._engine import EvaluationCall
    from llmgpbt.gp._refine import _Search

    s = _Search(params, TOY, EvaluationCall(toy_fitness, False), map, params.budget)
    s.seeds = [tuple(t) for t in seeds]
    return s


def _scanned_groups(s):
    """The group of each batch the current scan gives, to its end (every neighbour marked as evaluated)."""
    groups = []
    while True:
        batch = s.next_batch()
        if not batch:
            return groups
        groups.append(s.scan_group)
        s.values.update({t: [0.0] for t in batch})


def test_surveys_scan_the_cheap_groups_then_the_deep_search_all():
    from llmgpbt.gp._neighbourhood import LAST_GROUP

    seeds = random_population(5, 4, TOY, random.Random(0))
    s = _search(RefineParams(restarts=3, survey=1), seeds)
    depths = []
    for kicks in range(7):
        s.kicks = kicks
        depths.append(s.depth())
    assert depths == [1, 1, 1, 1, LAST_GROUP, LAST_GROUP, LAST_GROUP]  # the first search and 3 restarts survey
    assert _search(RefineParams(restarts=3, survey=1), seeds[:1]).depth() == LAST_GROUP  # nothing to survey
    # a survey's batches never hold a neighbour of a later group
    s.kicks, s.cur = 0, seeds[0]
    s.new_scan()
    groups = _scanned_groups(s)
    assert groups and max(groups) <= 1


def test_after_a_neutral_move_the_groups_its_equal_exhausted_are_skipped():
    seeds = random_population(3, 6, TOY, random.Random(1))
    s = _search(RefineParams(restarts=0), seeds)
    s.cur = seeds[0]
    s.new_scan()
    s.scan_from = 3
    seen = _scanned_groups(s)
    assert seen and set(seen) <= {0, 3, 4, 5} and 0 in seen  # shrinking edits still first, then group 3 on


def test_a_checkpoint_over_the_read_cap_is_refused_with_the_reason(tmp_path, monkeypatch):
    from llmgpbt.gp import _records

    out = str(tmp_path / "o")
    with pytest.raises(_Stop):
        refine(None, toy_fitness, params=SMALL, rng=3, nodes=TOY,
               run=RunOptions(out=out, checkpoint_every=2, progress=_kill_after(6)))
    monkeypatch.setattr(_records, "MAX_CHECKPOINT_BYTES", 100)
    with pytest.raises(ConfigError, match="the most this version reads"):
        refine(None, toy_fitness, params=SMALL, rng=3, nodes=TOY, run=RunOptions(out=out, resume=True))
