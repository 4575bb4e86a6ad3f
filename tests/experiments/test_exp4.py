"""exp4 (beyond the paper): its definition, a tiny run end to end, resume, and the CLI's refusals."""

import csv
import json
import math
import subprocess
import sys
import textwrap
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from llmgpbt import cli
from llmgpbt._errors import ConfigError, UnknownNameError
from llmgpbt.experiments import (
    EXP4_CASES,
    EXPERIMENT_HELP,
    RunSpec,
    build_experiment,
    case_name,
    near_optimum,
    parse_cases,
    reach_threshold,
    run_experiments,
)

ANSWERS = [
    "['f(', 'task_done?', 's(', 'localise', 'up', 'f(', 'have_block?', 's(', 'tuck', 'move_pick0', ')', ')', 'down', 'pick', 'move_place', 'place', ')', ')']",
    "['s(', 'localise', 'tuck', 'up', 'move_pick0', 'down', 'pick', 'up', 'move_place', 'down', 'place', ')']",
    "```python\n['f(', 'cube0_placed?', 's(', 'localise', 'up', 'move_pick0', 'pick', ')', ')']\n```",
]
CASE = ((1, "deterministic", "detailed"),)


@pytest.fixture
def recording(tmp_path):
    for s in (1, 2):
        for prompt in ("detailed", "minimal"):
            (tmp_path / f"rec-s{s}-{prompt}.json").write_text(json.dumps(
                {"world": "office", "scenario": s, "model": "test", "system": None, "user": "Take the cube.",
                 "responses": ANSWERS}))
    return str(tmp_path / "rec-s{scenario}-{prompt}.json")


def test_exp4_definition():
    base = RunSpec(method="gp-bt", responses="r-{scenario}-{prompt}.json")
    exp = build_experiment("exp4", base)
    assert exp.kind == "beyond" and len(exp.panels) == len(EXP4_CASES) == 9
    assert {(a.spec.scenario, a.spec.profile) for _, arms in exp.panels for a in arms} == \
        {(1, "deterministic"), (2, "deterministic"), (1, "stochastic-1"), (1, "stochastic-2"), (1, "stochastic-3")}
    for (panel, arms), (scenario, profile, start) in zip(exp.panels, EXP4_CASES):
        searches = [(a.spec.search, a.spec.method) for a in arms]
        if start == "random":
            assert searches == [("refine", "gp-bt"), ("paper", "gp-bt")]
        else:
            assert searches == [("refine", "llm-gp-bt"), ("paper", "llm-gp-bt"), ("paper", "gp-bt")]
            assert {a.spec.prompt for a in arms if a.spec.method == "llm-gp-bt"} == {start}
        for a in arms:
            assert (a.spec.scenario, a.spec.profile) == (scenario, profile)
            # the paper arms run the paper's 8000 generations; refine its own default budget
            assert a.spec.generations == 8000 and a.spec.budget is None
            # the same seeds in every arm
            assert [s.seed for s in a.runs(10, 0)] == list(range(10))
    # stochastic cases use the detailed answers only
    assert [c for c in EXP4_CASES if c[1] != "deterministic"] == \
        [(1, f"stochastic-{k}", "detailed") for k in (1, 2, 3)]
    assert near_optimum(1) == -15.11 and near_optimum(2) == -21.5
    assert reach_threshold(1) == -15.5 and reach_threshold(2) == -25.0


def test_exp4_paper_arms_are_the_runs_of_exp1_and_exp2():
    base = RunSpec(method="gp-bt", responses="r-{scenario}-{prompt}.json", budget=500)
    keys4 = {s.key() for _, arms in build_experiment("exp4", base).panels for a in arms if a.spec.search == "paper"
             for s in a.runs(10)}
    keys12 = {s.key() for name in ("exp1", "exp2") for _, arms in build_experiment(name, base).panels for a in arms
              for s in a.runs(10)}
    minimal = {s.key() for _, arms in build_experiment("exp1", replace(base, prompt="minimal")).panels for a in arms
               for s in a.runs(10)}
    assert keys4 <= keys12 | minimal
    # exp1-3 ignore exp4's refine budget: their runs keep their names
    assert RunSpec(method="gp-bt").key() == "gp-bt-s1-deterministic-p30-g8000-seed0-d93a9f8418"
    assert RunSpec(method="llm-gp-bt", scenario=2, profile="stochastic-2", responses="/x/office-s{scenario}-{prompt}.json",
                   prompt="minimal", seed=3).key() == "llm-gp-bt-minimal-s2-stochastic-2-p30-g8000-seed3-0476aee11e"
    refine = [s.key() for _, arms in build_experiment("exp4", base).panels for a in arms if a.spec.search == "refine"
              for s in a.runs(2)]
    assert len(set(refine)) == len(refine) and all(k.startswith("refine-") and "-b500-" in k for k in refine)


def test_cases_and_names():
    assert parse_cases("all") == EXP4_CASES
    assert parse_cases("s2-deterministic-random, s1-stochastic-2-detailed") == \
        ((2, "deterministic", "random"), (1, "stochastic-2", "detailed"))
    assert [case_name(c) for c in EXP4_CASES[:1]] == ["s1-deterministic-detailed"]
    with pytest.raises(UnknownNameError, match="did you mean"):
        parse_cases("s1-deterministic-detaild")
    with pytest.raises(ConfigError, match="search"):
        RunSpec(method="gp-bt", search="fast")


@settings(max_examples=200, deadline=None)
@given(st.permutations(EXP4_CASES), st.integers(1, len(EXP4_CASES)))
def test_case_list_round_trip(cases, n):
    chosen = tuple(cases[:n])
    assert parse_cases(",".join(case_name(c) for c in chosen)) == chosen
    assert parse_cases(",".join(case_name(c) for c in chosen + chosen)) == chosen  # each case once


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=80))
def test_case_list_from_any_text_is_cases_or_a_typed_error(text):
    try:
        got = parse_cases(text)
    except (UnknownNameError, ConfigError):
        return
    assert got and set(got) <= set(EXP4_CASES)


def _figure_scales(monkeypatch):
    """The x scale of every axis of every figure saved (as PNG, to a file or to bytes)."""
    import matplotlib.figure

    scales = []
    save = matplotlib.figure.Figure.savefig

    def savefig(fig, *args, **kwargs):
        scales.append([ax.get_xscale() for ax in fig.axes])
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    return scales


def test_tiny_exp4_end_to_end_and_resume(tmp_path, recording, monkeypatch):
    scales = _figure_scales(monkeypatch)
    out = tmp_path / "out"
    base = RunSpec(method="gp-bt", generations=2, population=6, responses=recording, budget=60)
    logs = []
    (report,) = run_experiments(["exp4"], base, runs=1, out=out, workers=1, log=logs.append, cases=CASE)
    text = report.read_text()
    assert logs[0] == "0 run(s) already finished, 3 to do"
    for label in ("refine, detailed answers", "LLM-GP-BT (paper)", "GP-BT (paper)"):
        assert f"| {label} | 1 |" in text
    assert "1000 fresh episodes" in text and "-15.11" in text and "Mann-Whitney" in text
    d = out / "exp4"
    runs = list(csv.DictReader(open(d / "runs.csv")))
    summary = list(csv.DictReader(open(d / "summary.csv")))
    curves = list(csv.DictReader(open(d / "curves.csv")))
    assert [r["arm"] for r in summary] == ["refine, detailed answers", "LLM-GP-BT (paper)", "GP-BT (paper)"]
    assert {r["search"] for r in runs} == {"refine", "paper"} and len(runs) == 3
    refine = next(r for r in runs if r["search"] == "refine")
    result = json.loads(next((out / "runs").glob("refine-*/result.json")).read_text())
    assert result["search"] == "refine" and result["episodes"] <= 60 + 30  # the budget, the filter's 30 on top
    assert float(refine["final_best"]) == pytest.approx(result["final_best"])
    assert 0.0 <= float(refine["reeval_completed"]) <= 1.0 and math.isfinite(float(refine["reeval_mean"]))
    assert {c["arm"] for c in curves} == {r["arm"] for r in summary}
    # the figure: a PNG with a log episodes axis, not blank
    import matplotlib.image

    png = matplotlib.image.imread(d / "exp4-1.png")
    assert png.ndim == 3 and png.shape[0] > 200 and float(np.std(png[..., :3])) > 0.05
    # the experiment's figure is the one with two panels (a run folder's own curve has one)
    assert [s for s in scales if len(s) == 2] == [["log", "log"]]

    # resumed: finished runs are never redone; a lost result is the only run done again
    stamps = {p: p.stat().st_mtime_ns for p in (out / "runs").glob("*/result.json")}
    logs.clear()
    run_experiments(["exp4"], base, runs=1, out=out, workers=1, log=logs.append, cases=CASE)
    assert logs == ["3 run(s) already finished, 0 to do"]
    assert stamps == {p: p.stat().st_mtime_ns for p in stamps}
    victim = next(p for p in stamps if p.parent.name.startswith("refine-"))
    victim.unlink()
    logs.clear()
    run_experiments(["exp4"], base, runs=1, out=out, workers=1, log=logs.append, cases=CASE)
    assert logs[0] == "2 run(s) already finished, 1 to do"
    assert json.loads(victim.read_text())["best_tree"] == result["best_tree"]
    assert all(p.stat().st_mtime_ns == t for p, t in stamps.items() if p != victim)


def test_cli_out_file_is_exit_2(tmp_path, recording, capsys):
    target = tmp_path / "a-file"
    target.write_text("x")
    code = cli.main(["experiment", "exp4", "--responses", recording, "--out", str(target), "--runs", "1"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and "a-file" in err and target.read_text() == "x"


def test_cli_missing_responses_is_exit_2(tmp_path, capsys):
    code = cli.main(["experiment", "exp4", "--responses", str(tmp_path / "none-s{scenario}-{prompt}.json"),
                     "--out", str(tmp_path / "o"), "--runs", "1", "--cases", "s1-deterministic-minimal"])
    err = capsys.readouterr().err
    assert code == 2 and "no such file" in err and "none-s1-minimal.json" in err and "Traceback" not in err


@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3", "exp4"])
def test_per_experiment_help(name, capsys):
    try:
        code = cli.main(["experiment", name, "--help"])
    except SystemExit as exc:  # argparse's help exits
        code = exc.code
    text = capsys.readouterr().out
    assert code == 0
    first = text.split("\n\n")[0].replace("\n", " ")
    assert first.startswith(f"{name}: ") and " ".join(EXPERIMENT_HELP[name].split()[:6]) in first
    others = [n for n in EXPERIMENT_HELP if n != name]
    assert not any(first.startswith(f"{n}:") for n in others)


def test_second_suite_into_a_locked_folder_is_refused(tmp_path, recording, capsys):
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sys, time
        from pathlib import Path
        from llmgpbt._lock import run_lock
        with run_lock(Path({str(out)!r}), what="experiment suite"):
            print("locked", flush=True)
            time.sleep(60)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        base = RunSpec(method="gp-bt", generations=2, population=6, responses=recording)
        with pytest.raises(ConfigError, match="in use by another experiment suite"):
            run_experiments(["exp1"], base, runs=1, out=out, workers=1, log=lambda m: None)
        code = cli.main(["experiment", "exp1", "--responses", recording, "--out", str(out), "--runs", "1",
                         "--generations", "2", "--workers", "1"])
        err = capsys.readouterr().err
        assert code == 2 and "Traceback" not in err and str(holder.pid) in err
        assert not (out / "runs").exists() or not any((out / "runs").iterdir())  # nothing was run
    finally:
        holder.kill()
        holder.wait()


def test_bad_settings_refused_before_any_run(tmp_path, recording, capsys):
    out = tmp_path / "o"
    code = cli.main(["experiment", "exp4", "--responses", recording, "--out", str(out), "--runs", "1",
                     "--budget", "10"])
    err = capsys.readouterr().err
    assert code == 2 and "budget (10)" in err and "Traceback" not in err and not out.exists()
