"""A run of the paper's experiments (exp1-3) gives exactly what it gave before the new search method existed.

tests/data/paper_runs_golden.json was made by the code before the change
(shortened runs: 60 generations); LLM-GP-BT runs replay the recorded answers.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from llmgpbt.experiments import RunSpec, execute_run

TABLE = json.loads((Path(__file__).parents[1] / "data" / "paper_runs_golden.json").read_text())


@pytest.mark.parametrize("row", TABLE["rows"], ids=lambda r: f"{r['method']}-s{r['scenario']}-{r['profile']}")
def test_paper_run_unchanged(row, shared_data, tmp_path):
    responses = str(shared_data / "llm-responses" / "office-s{scenario}-{prompt}.json")
    spec = RunSpec(method=row["method"], scenario=row["scenario"], profile=row["profile"],
                   generations=row["generations"], seed=row["seed"], prompt=row["prompt"], responses=responses)
    result = execute_run(spec, tmp_path)
    assert result["final_best"].hex() == row["final_best"]
    assert result["episodes"] == row["episodes"]
    assert result["best_tree"] == row["best_tree"]
