"""The main job as the README runs it: the embedded model, offline, finds a tree that completes scenario 1."""

import json

import pytest


@pytest.mark.slow
def test_plan_with_the_embedded_model_completes_scenario_1(tmp_path, capsys, monkeypatch):
    from llmgpbt.cli import main

    monkeypatch.setenv("LLMGPBT_CACHE_DIR", str(tmp_path / "cache"))  # a fresh install: no cached answers
    for name in ("OPENAI_API_KEY",):  # provider auto must choose the embedded model
        monkeypatch.delenv(name, raising=False)
    out = tmp_path / "run"
    assert main(["plan", "Take the cube to the place table and place it there.", "--out", str(out),
                 "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["completed"] is True and summary["completed_rate"] == 1.0
    assert summary["best_fitness"] > -20 and summary["reevaluated"]["fitness_mean"] > -20
    assert summary["episodes"] >= summary["filter_episodes"] >= 0
    # the LLM phase is bounded in time (--llm-seconds): the transcript holds every first answer it counted
    counts = summary["llm"]
    assert counts["distinct"] + counts["filled"] == 30
    if counts["answers"]:  # the recording provider writes the transcript once a request is answered
        transcript = json.loads((out / "transcript.json").read_text())
        assert 0 < len(transcript["responses"]) <= counts["answers"]
    assert summary["total_seconds"] < 300
