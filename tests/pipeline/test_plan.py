"""LLM-GP-BT end to end with a scripted LLM: folder contents, fill policy, counting, reproducibility."""

import csv
import json
import random

import pytest

from llmgpbt import ConfigError
from llmgpbt.gp import NodeSet
from llmgpbt.llm.testing import ScriptedProvider
from llmgpbt.pipeline import PlanConfig, fill_population, plan
from llmgpbt.world import make_world

GOOD = "['f(', 'task_done?', 's(', 'localise', 'up', 'f(', 'have_block?', 's(', 'tuck', 'move_pick0', ')', ')', 'down', 'pick', 'move_place', 'place', ')', ')']"
BAD = "Here is my plan: s( localise fly_away )"


def provider(answers):
    return ScriptedProvider(lambda req: [answers[i % len(answers)] for i in range(req.n)])


def test_plan_writes_the_run_folder(tmp_path):
    cfg = PlanConfig(population=8, generations=30, patience=None, seed=3, method="paper")
    res = plan("office", {"scenario": 1}, "Take the cube to the place table.", provider([GOOD, BAD]), cfg,
               out=tmp_path)
    for name in ("settings.json", "transcript.json", "candidates.json", "initial_population.csv", "curve.csv",
                 "curve.png", "best.txt", "best_functional.txt", "best.png", "best.svg", "best.xml", "summary.json"):
        assert (tmp_path / name).is_file(), name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["completed"] and summary["best_fitness"] > -15.2
    # the filter simulated the one distinct valid tree: one episode, counted in the total
    assert summary["filter_episodes"] == 1 == res.filter_episodes
    assert res.episodes == res.filter_episodes + res.gp.episodes
    rows = list(csv.DictReader(open(tmp_path / "initial_population.csv")))
    assert len(rows) == 8 and rows[0]["source"] == "llm"
    assert {r["source"] for r in rows[1:]} == {"mutation"}  # the default fill policy
    curve = list(csv.DictReader(open(tmp_path / "curve.csv")))
    assert int(curve[0]["episodes"]) >= 1
    transcript = json.loads((tmp_path / "transcript.json").read_text())
    assert transcript["responses"] and "system" in transcript
    stats = json.loads((tmp_path / "candidates.json").read_text())["stats"]
    assert stats["problems"]  # the bad answer was rejected and regenerated


def test_plan_is_reproducible_and_does_not_resimulate_filtered_trees(tmp_path):
    cfg = PlanConfig(population=6, generations=20, patience=None, seed=1, method="paper")
    a = plan("office", {"scenario": 1}, "task", provider([GOOD]), cfg)
    b = plan("office", {"scenario": 1}, "task", provider([GOOD]), cfg)
    assert a.best_tree == b.best_tree and a.curve == b.curve
    # the GP's initial evaluation reuses the filter's fitness: 1 filter episode + 5 fill mutants
    assert a.gp.records[0]["episodes"] == 5


def test_fill_policies():
    nodes = NodeSet.of(make_world("office").catalogue)
    acc = [tuple(GOOD.replace("'", "").strip("[]").split(", "))]
    trees, src = fill_population(acc, 10, nodes, random.Random(0), "mutate")
    assert len(set(trees)) == 10 and src.count("mutation") == 9
    trees, src = fill_population(acc, 10, nodes, random.Random(0), "random")
    assert src.count("random") == 9 and all(len(t) <= 6 for t in trees[1:])
    trees, src = fill_population([], 4, nodes, random.Random(0), "mutate")
    assert src == ["random"] * 4  # nothing accepted: random trees


def test_bad_settings_fail_before_work():
    with pytest.raises(ConfigError, match="fill policy"):
        PlanConfig(fill="copy")
    with pytest.raises(ConfigError, match="population"):
        PlanConfig(population=1)
