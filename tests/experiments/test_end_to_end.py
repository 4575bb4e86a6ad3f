"""A small experiment end to end: report, CSV and figures exist and agree; resume redoes only unfinished runs."""

import csv
import json

import pytest

from llmgpbt.experiments import RunSpec, run_experiments

ANSWERS = [
    "['f(', 'task_done?', 's(', 'localise', 'up', 'f(', 'have_block?', 's(', 'tuck', 'move_pick0', ')', ')', 'down', 'pick', 'move_place', 'place', ')', ')']",
    "['s(', 'localise', 'tuck', 'up', 'move_pick0', 'down', 'pick', 'up', 'move_place', 'down', 'place', ')']",
    "```python\n['f(', 'cube0_placed?', 's(', 'localise', 'up', 'move_pick0', 'pick', ')', ')']\n```",
]


@pytest.fixture
def recording(tmp_path):
    for s in (1, 2):
        (tmp_path / f"rec-s{s}.json").write_text(json.dumps(
            {"world": "office", "scenario": s, "model": "test", "system": None, "user": "Take the cube.",
             "responses": ANSWERS}))
    return str(tmp_path / "rec-s{scenario}.json")


def test_small_experiment_and_resume(tmp_path, recording):
    out = tmp_path / "out"
    base = RunSpec(method="gp-bt", generations=15, population=6, responses=recording)
    logs = []
    reports = run_experiments(["exp1"], base, runs=2, out=out, workers=2, log=logs.append)
    report = reports[0].read_text()
    assert "| GP-BT | 2 |" in report and "| LLM-GP-BT | 2 |" in report and "Mann-Whitney" in report
    for i in (1, 2):
        assert (out / "exp1" / f"exp1-{i}.png").stat().st_size > 1000
    curves = list(csv.DictReader(open(out / "exp1" / "curves.csv")))
    summary = list(csv.DictReader(open(out / "exp1" / "summary.csv")))
    assert len(summary) == 4
    # one row per step of each run's best-so-far curve, and its last generation
    assert {(c["panel"], c["arm"], c["seed"]) for c in curves if c["generation"] == "15"} == \
        {(f"Scenario {s}", a, str(seed)) for s in (1, 2) for a in ("GP-BT", "LLM-GP-BT") for seed in (0, 1)}
    # the table and the CSV agree with the runs' own results
    results = [json.loads(p.read_text()) for p in (out / "runs").glob("*/result.json")]
    assert len(results) == 8
    gp1 = [r["final_best"] for r in results if r["spec"]["method"] == "gp-bt" and r["spec"]["scenario"] == 1]
    row = next(r for r in summary if r["panel"] == "Scenario 1" and r["arm"] == "GP-BT")
    assert float(row["final_mean"]) == pytest.approx(sum(gp1) / 2)
    for r in results:
        last = [c for c in curves if int(c["seed"]) == r["spec"]["seed"]
                and c["arm"] == ("GP-BT" if r["spec"]["method"] == "gp-bt" else "LLM-GP-BT")
                and c["panel"] == f"Scenario {r['spec']['scenario']}"][-1]
        assert float(last["best_fitness"]) == pytest.approx(r["final_best"])
        if r["spec"]["method"] == "llm-gp-bt":
            assert r["filter_episodes"] > 0 and r["curve"][0][0] >= r["filter_episodes"]

    # an interrupted experiment: one run lost its result; only that one is redone
    victim = next((out / "runs").glob("llm-gp-bt*seed1*"))
    before = {p: p.stat().st_mtime_ns for p in (out / "runs").glob("*/result.json") if p.parent != victim}
    (victim / "result.json").unlink()
    logs.clear()
    run_experiments(["exp1"], base, runs=2, out=out, workers=1, log=logs.append)
    assert logs[0] == "7 run(s) already finished, 1 to do"
    assert (victim / "result.json").is_file()
    assert before == {p: p.stat().st_mtime_ns for p in before}
