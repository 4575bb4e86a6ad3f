"""The re-evaluated figure of a summary is exactly what the printed `llmgpbt evaluate` command prints."""

import json
import shlex

import pytest

from llmgpbt import ConfigError
from llmgpbt.cli import main
from llmgpbt.pipeline import DETERMINISTIC_EPISODES, STOCHASTIC_EPISODES, WorldFitness, evaluation_rng, reevaluate
from llmgpbt.world import make_world

GOOD = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"


def evaluate_json(args, capsys):
    assert main([*args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("seed, episodes, options", [(0, 20, {}), (7, 5, {"scenario": 2}),
                                                     (3, 12, {"profile": "stochastic-1"})])
def test_reevaluate_equals_llmgpbt_evaluate(seed, episodes, options, capsys):
    world = make_world("office", **options)
    r = reevaluate(world, GOOD.split(), seed=seed, episodes=episodes)
    flags = [x for k, v in options.items() for x in (f"--{k}", str(v))]
    row = evaluate_json(["evaluate", GOOD, *flags, "--seed", str(seed), "--episodes", str(episodes)], capsys)
    assert (r.fitness_mean, r.fitness_std, r.completed_rate, r.episodes) == (
        row["fitness_mean"], row["fitness_std"], row["completed_rate"], row["episodes"])


def test_default_episodes_ask_the_world_through_the_tree():
    det = reevaluate(make_world("office"), GOOD.split(), seed=0)
    assert det.episodes == DETERMINISTIC_EPISODES and not det.stochastic
    noisy = reevaluate(make_world("office", profile="stochastic-2"), GOOD.split(), seed=0)
    assert noisy.episodes == STOCHASTIC_EPISODES and noisy.stochastic
    # the probe's episodes are the first of the longer evaluation: one stream, one seed
    probe = reevaluate(make_world("office", profile="stochastic-2"), GOOD.split(), seed=0, episodes=20)
    assert probe.fitness_mean != noisy.fitness_mean


def test_bad_seeds_and_episodes_are_config_errors():
    with pytest.raises(ConfigError, match="seed"):
        evaluation_rng(-1)
    with pytest.raises(ConfigError, match="episodes"):
        reevaluate(make_world("office"), GOOD.split(), seed=0, episodes=0)


@pytest.mark.parametrize("command", ["plan", "evolve"])
def test_the_printed_command_reproduces_the_printed_figure(tmp_path, capsys, command):
    rec = tmp_path / "rec.json"
    rec.write_text(json.dumps({"world": "office", "scenario": 1, "responses": [GOOD]}))
    common = ["--method", "paper", "--generations", "10", "--seed", "4", "--quiet", "--profile", "stochastic-1",
              "--reevaluate", "30"]
    if command == "plan":
        args = ["plan", "task", "--provider", "replay", "--responses", str(rec), "--population", "4",
                "--out", str(tmp_path / "run"), *common]
    else:
        args = ["evolve", *common]
    assert main(args) == 0
    out = capsys.readouterr().out
    fitness_line = next(x for x in out.splitlines() if x.startswith("fitness"))
    figure = float(fitness_line.split()[1])
    line = next(x for x in out.splitlines() if x.startswith("reproduce"))
    argv = shlex.split(line.split(None, 1)[1])
    assert argv[:2] == ["llmgpbt", "evaluate"] and "--profile" in argv
    row = evaluate_json(argv[1:], capsys)
    assert f"{row['fitness_mean']:.4f}" == f"{figure:.4f}" and row["episodes"] == 30


def test_world_fitness_weights_are_used_for_the_reevaluation():
    fitness = WorldFitness("office", {"scenario": 1})
    a = reevaluate(fitness.world, GOOD.split(), seed=0, episodes=3, weights=fitness.weights)
    b = reevaluate(fitness.world, GOOD.split(), seed=0, episodes=3)
    assert a == b
