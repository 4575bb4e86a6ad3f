"""The main job as the README runs it: the embedded model, offline, finds a tree that completes scenario 1."""

import json

import pytest


@pytest.mark.slow
def test_plan_with_the_embedded_model_completes_scenario_1(tmp_path, capsys, monkeypatch):
    from llmgpbt.cli import main

    monkeypatch.setenv("LLMGPBT_CACHE_DIR", str(tmp_path / "cache"))  # a fresh install: no cached answers
    out = tmp_path / "run"
    assert main(["plan", "Take the cube to the place table and place it there.", "--out", str(out),
                 "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["completed"] is True
    assert summary["best_fitness"] > -20
    assert summary["filter_episodes"] > 0 and summary["episodes"] > summary["filter_episodes"]
    transcript = json.loads((out / "transcript.json").read_text())
    assert len(transcript["responses"]) == 30
