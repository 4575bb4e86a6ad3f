"""Catalogue-only worlds: a YAML file with skills and an effect model runs without Python."""

import json
import warnings
from pathlib import Path

import pytest

import llmgpbt.world
from llmgpbt import ConfigError, UnknownNameError
from llmgpbt.bt import tokenize
from llmgpbt.fitness import Evaluator
from llmgpbt.world import DeclarativeWorld, check_world, load_catalogue, make_world

TEA = Path(llmgpbt.world.__file__).with_name("examples") / "tea.yaml"
OPTIMUM = "s( fill_kettle switch_on wait_boil pour_tea )"


def test_the_packaged_example_runs():
    world = make_world(str(TEA))
    assert isinstance(world, DeclarativeWorld) and world.name == "tea"
    assert world.default_task == "Make a cup of tea." and "kitchen robot" in world.robot_description
    ev = Evaluator(world)
    fit, done = ev.score(tokenize(OPTIMUM), 0)
    assert done and fit == pytest.approx(-(0.5 * 5 + 0.1 * 57))
    assert world.reference().best_fitness == pytest.approx(fit)
    wrong_order, done = ev.score(tokenize("s( switch_on fill_kettle wait_boil pour_tea )"), 0)
    assert not done and wrong_order < -100
    assert load_catalogue(TEA).names == world.catalogue.names  # a world file is also a catalogue


def test_failures_follow_the_profile():
    ev = Evaluator(make_world(str(TEA)))
    runs = [ev(tokenize(OPTIMUM), __import__("numpy").random.default_rng(s)) for s in range(40)]
    assert any(r.terms["failures"] > 0 for r in runs) and all(r.completed for r in runs)
    det = Evaluator(make_world(str(TEA), profile="deterministic"))
    assert {det.score(tokenize(OPTIMUM), s) for s in range(20)} == {(-8.2, True)}
    with pytest.raises(UnknownNameError, match="did you mean `deterministic`"):
        make_world(str(TEA), profile="determinstic")
    with pytest.raises(ConfigError, match="unknown options"):
        make_world(str(TEA), scenario=2)


def test_checker_finds_no_problem():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_world(make_world(str(TEA))) == []
        assert check_world(make_world(str(TEA), profile="deterministic")) == []


def test_a_short_gp_improves_on_random_trees():
    from llmgpbt.gp import GPParams, NodeSet, evolve

    world = make_world(str(TEA), profile="deterministic")
    ev = Evaluator(world)
    result = evolve(None, lambda tokens, seed: ev.score(tokens, seed)[0],
                    params=GPParams(population=20, generations=60), rng=1, nodes=NodeSet.of(world.catalogue))
    fit, done = ev.score(tuple(result.best_tree), 0)
    assert done and fit > -15  # the optimum is -8.2; an incomplete tree costs over 100


def test_evaluate_command(capsys):
    from llmgpbt.cli import main

    assert main(["evaluate", "--world", str(TEA), OPTIMUM, "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["completed"] is True and out["fitness_mean"] == pytest.approx(-8.2, abs=0.5)


GOOD = """
world: lamp
initial: {lamp_on: false}
goal: {lamp_on: true}
skills:
  - {name: press, kind: action, description: press the switch., effects: {lamp_on: true}}
  - {name: 'lamp_on?', kind: condition, description: the lamp is on.}
"""


def test_a_minimal_file(tmp_path):
    p = tmp_path / "lamp.yaml"
    p.write_text(GOOD)
    world = make_world(str(p))
    assert world.name == "lamp" and world.default_task is None
    assert Evaluator(world).score(("press",), 0) == (-(0.5 + 0.1 * 1), True)  # one node, one second


@pytest.mark.parametrize("change, match", [
    (("initial: {lamp_on: false}", "initial: {lamp_on: maybe}"), r"initial\.lamp_on: expected true or false"),
    (("goal: {lamp_on: true}", "goal: {lamp_of: true}"), r"goal: unknown fact 'lamp_of' \(did you mean `lamp_on`"),
    (("goal: {lamp_on: true}\n", ""), "goal: missing"),
    (("effects: {lamp_on: true}", "effects: {lamp: true}"), r"skills\[0\] \('press'\)\.effects: unknown fact 'lamp'"),
    (("effects: {lamp_on: true}", "effects: {lamp_on: true}, p_fail: 2"),
     r"skills\[0\] \('press'\)\.p_fail: expected a number from 0 to 1"),
    (("effects: {lamp_on: true}", "effects: {lamp_on: true}, seconds: -1"), r"\.seconds: expected a number"),
    (("effects: {lamp_on: true}", "effect: {lamp_on: true}"), "unknown key 'effect' \\(did you mean `effects`"),
    (("description: the lamp is on.}", "description: the lamp is on., reads: light}"),
     r"skills\[1\] \('lamp_on\?'\)\.reads: unknown fact 'light'"),
    (("description: the lamp is on.}", "description: the lamp is on., reads: [lamp_on]}"),
     r"\.reads: unknown fact \['lamp_on'\]"),
    (("description: the lamp is on.}", "description: the lamp is on., effects: {lamp_on: true}}"),
     "a condition only reads a fact"),
    (("world: lamp", "world: lamp\ngoals: x"), "unknown key 'goals' \\(did you mean `goal`"),
    (("world: lamp", "world: lamp\nreference: {best: 1}"), "reference: expected a mapping with best_fitness"),
    (("world: lamp", "world: lamp\nweights: {nodes: 1, terms: {time: [1, 1]}}"),
     r"weights\.terms\.time: unknown term"),
    (("world: lamp", "world: lamp\nweights: {nodes: 1, terms: {elapsed: 5}}"),
     r"weights\.terms\.elapsed: expected \[weight, power\]"),
    (("skills:", "skills: ["), "line .*: not valid YAML"),
])
def test_errors_name_the_file_and_the_key(tmp_path, change, match):
    p = tmp_path / "lamp.yaml"
    p.write_text(GOOD.replace(*change))
    with pytest.raises(ConfigError, match=match) as info:
        make_world(str(p))
    assert str(p) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        make_world(str(tmp_path / "nope.yaml"))


# -- the parser never fails with anything but a ConfigError ------------------------------------------------------

from hypothesis import given, settings, strategies as st  # noqa: E402

_scalars = st.one_of(st.none(), st.booleans(), st.integers(-3, 3), st.floats(allow_nan=True), st.text(max_size=6))
_facts = st.sampled_from(["a", "b", "c", "d"])
_fact_maps = st.one_of(st.dictionaries(_facts, st.booleans(), max_size=3), _scalars,
                       st.dictionaries(_facts, _scalars, max_size=2))
_skill = st.fixed_dictionaries(
    {"name": st.sampled_from(["go", "stop", "a?", "b?", "", "x y"]),
     "kind": st.sampled_from(["action", "condition", "verb"]),
     "description": st.one_of(st.just("d."), _scalars)},
    optional={"requires": _fact_maps, "effects": _fact_maps, "p_fail": _scalars, "seconds": _scalars,
              "reads": st.one_of(_facts, _scalars, st.lists(_facts, max_size=2)), "facts": st.one_of(st.text(max_size=5), _scalars)})
_data = st.fixed_dictionaries(
    {"skills": st.one_of(st.lists(_skill, max_size=4), _scalars)},
    optional={"initial": _fact_maps, "goal": _fact_maps, "world": _scalars, "task": _scalars,
              "weights": st.one_of(_scalars, st.just({"nodes": 1, "terms": {}}), st.fixed_dictionaries(
                  {"nodes": _scalars, "terms": st.dictionaries(st.sampled_from(["elapsed", "x"]), st.one_of(
                      _scalars, st.lists(_scalars, max_size=3)), max_size=2)})),
              "reference": st.one_of(_scalars, st.dictionaries(st.sampled_from(["best_fitness", "trees"]), _scalars))})


@settings(max_examples=300, deadline=None)
@given(_data)
def test_any_data_gives_a_model_or_a_config_error(data):
    from llmgpbt.world._declarative import DeclarativeWorld, world_model_from_data

    try:
        model = world_model_from_data(data, "w.yaml")
    except ConfigError as exc:
        assert "w.yaml" in str(exc)
        return
    world = DeclarativeWorld(model)
    tokens = (model.catalogue.actions[0],) if model.catalogue.actions else (model.catalogue.names[0],)
    res = world.run_episode(tokens, __import__("numpy").random.default_rng(0))
    assert res.runs[0].terms["steps_to_goal"] >= 0
    Evaluator(world).score(tokens, 0)  # the weights are usable
