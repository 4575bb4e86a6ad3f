"""--method paper reproduces the published GP exactly; refine is the default; budgets, re-evaluation, counts."""

import json
import re
from pathlib import Path

import pytest

from llmgpbt import ConfigError, UnknownNameError
from llmgpbt.cli import main
from llmgpbt.gp import GPParams
from llmgpbt.llm.testing import ScriptedProvider
from llmgpbt.pipeline import METHODS, PlanConfig, WorldFitness, method_params, plan, search

GOLDEN = json.loads((Path(__file__).parent / "data" / "paper_plan_golden.json").read_text())
GOOD = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"


def in_order(answers):
    """A provider serving ``answers`` in order, cycling: the recorded answers, independent of replay matching."""
    pos = [0]

    def script(req):
        got = [answers[(pos[0] + i) % len(answers)] for i in range(req.n)]
        pos[0] += req.n
        return got

    return ScriptedProvider(script)


@pytest.mark.parametrize("case", GOLDEN["plan"], ids=lambda c: f"{c['recording']}-{c['config']['seed']}")
def test_plan_method_paper_equals_the_stored_result_of_the_code_before_methods(case, shared_data):
    answers = json.loads((shared_data / "llm-responses" / case["recording"]).read_text())["responses"]
    cfg = dict(case["config"])
    cfg.setdefault("patience", None)
    res = plan("office", case["world_options"], GOLDEN["task"], in_order(answers), PlanConfig(**cfg, method="paper"))
    got = {"best_tree": " ".join(res.best_tree), "best_fitness": res.best_fitness, "episodes": res.episodes,
           "filter_episodes": res.filter_episodes, "generations": res.generations, "stopped": res.stopped}
    assert got == case["expected"]
    assert res.gp.method == "paper"


@pytest.mark.parametrize("case", GOLDEN["evolve"], ids=lambda c: " ".join(c["args"]))
def test_evolve_method_paper_equals_the_stored_result(case, capsys):
    assert main(["evolve", "--method", "paper", *case["args"], "--json", "--quiet", "--reevaluate", "0"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert {k: summary[k] for k in case["expected"]} == case["expected"]
    assert summary["method"] == "paper" and summary["reevaluated"] is None


def test_refine_is_the_default_of_plan_and_evolve():
    assert METHODS[0] == "refine" and PlanConfig().method == "refine"
    from llmgpbt.cli._main import build_parser

    parser = build_parser()
    assert parser.parse_args(["evolve"]).method == "refine"
    assert parser.parse_args(["plan", "x"]).method == "refine"


def test_plan_with_refine_finds_a_completing_tree_and_reports_every_field(tmp_path, capsys):
    assert main(["plan", "task", "--provider", "replay", "--responses", str(_recording(tmp_path, [GOOD] * 3)),
                 "--population", "6", "--budget", "3000", "--out", str(tmp_path / "run"), "--json", "--quiet"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["method"] == "refine" and s["completed"] is True and s["best_fitness"] > -16
    assert s["episodes"] <= 3000  # the filter's episodes included in the budget
    assert s["filter_episodes"] <= s["episodes_to_best"] <= s["episodes"]
    r = s["reevaluated"]
    assert set(r) >= {"episodes", "fitness_mean", "fitness_std", "completed_rate"}
    assert r["episodes"] == 20 and s["completed_rate"] == r["completed_rate"] == 1.0
    assert s["best_known"] is not None and s["best_known"] >= r["fitness_mean"] - 0.5


def _recording(tmp_path, answers):
    path = tmp_path / "rec.json"
    path.write_text(json.dumps({"world": "office", "scenario": 1, "responses": answers}))
    return path


@pytest.mark.parametrize("method", METHODS)
def test_evolve_budget_is_honoured_by_every_method(method, capsys):
    extra = ["--generations", "3000"] if method == "paper" else []
    assert main(["evolve", "--method", method, "--budget", "2000", *extra, "--json", "--quiet",
                 "--reevaluate", "3"]) == 0
    s = json.loads(capsys.readouterr().out)
    # the paper's GP stops after the generation in which the budget is reached (at most one generation more)
    assert s["episodes"] <= 2000 + (200 if method == "paper" else 0)
    assert s["method"] == method and s["reevaluated"]["episodes"] == 3
    assert s["stopped"] in ("budget", "converged", "target")


def test_evolve_summary_has_a_completed_line_and_the_reproducing_command(capsys):
    assert main(["evolve", "--method", "paper", "--generations", "30", "--quiet", "--reevaluate", "5",
                 "--scenario", "1"]) == 0
    out = capsys.readouterr().out
    assert "completed" in out and "re-evaluation episodes" in out
    line = next(x for x in out.splitlines() if x.startswith("reproduce"))
    assert "llmgpbt evaluate" in line and "--seed 0 --episodes 5" in line and "--scenario 1" in line


def test_paper_options_given_with_refine_are_an_error_not_ignored(capsys):
    assert main(["evolve", "--generations", "50"]) == 2
    assert "--method paper" in capsys.readouterr().err
    assert main(["plan", "x", "--patience", "10", "--provider", "replay", "--responses", "nope.json"]) == 2
    assert "--patience: setting(s) of --method paper" in capsys.readouterr().err


def test_search_dispatch_checks_method_and_params():
    fitness = WorldFitness("office", {"scenario": 1})
    with pytest.raises(UnknownNameError, match="search method 'annealing'; known: paper, refine"):
        search("annealing", None, fitness, nodes=fitness.nodes, rng=0)
    with pytest.raises(ConfigError, match="GPParams"):
        search("refine", None, fitness, nodes=fitness.nodes, rng=0, params=GPParams(generations=2))
    with pytest.raises(ConfigError, match="--crossover"):
        method_params("refine", crossover=0.5)
    res = search("paper", None, fitness, nodes=fitness.nodes, rng=0, params=GPParams(population=6, generations=2))
    assert res.method == "paper" and res.generations == 2


def test_summary_counts_agree_on_stderr_in_the_summary_and_in_the_run_folder(tmp_path, capsys):
    bad = "s( localise fly_away )"
    rec = _recording(tmp_path, [GOOD, GOOD, bad, GOOD.replace("up ", ""), GOOD])
    out = tmp_path / "run"
    assert main(["plan", "task", "--provider", "replay", "--responses", str(rec), "--population", "6",
                 "--method", "paper", "--generations", "5", "--out", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    s = json.loads(cap.out)
    c = s["llm"]
    assert c["accepted"] == c["distinct"] + c["duplicates"] and c["distinct"] + c["filled"] == 6
    assert c["duplicates"] > 0  # the same tree answered twice is counted, not dropped silently
    m = re.search(r"(\d+) answers?, (\d+) valid, (\d+) accepted \((\d+) distinct, (\d+) duplicates?\); "
                  r"(\d+) filled \(mutate\)", cap.err)
    assert m and [int(x) for x in m.groups()] == [c[k] for k in ("answers", "valid", "accepted", "distinct",
                                                                  "duplicates", "filled")]
    assert json.loads((out / "candidates.json").read_text())["counts"] == c
    assert json.loads((out / "summary.json").read_text())["llm"] == c


def test_completes_is_the_task_check_refine_converges_on():
    fitness = WorldFitness("office", {"scenario": 1})
    assert fitness.completes(tuple(GOOD.split()))
    assert not fitness.completes(("localise",))
    assert fitness.completes(tuple(GOOD.split())) == fitness.score(tuple(GOOD.split()), 0)[1]
