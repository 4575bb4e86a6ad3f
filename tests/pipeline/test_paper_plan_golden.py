"""``llmgpbt plan --method paper`` with the recorded answers gives exactly what the paper's method gave before.

The stored table was made by the code before the new search method existed
(tests/data/paper_plan_golden.json): the replayed answers (their sampling
depends on the exact prompt), the filter and the paper's GP must all be
unchanged for these figures to match.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from llmgpbt.cli import main

TABLE = json.loads((Path(__file__).parents[1] / "data" / "paper_plan_golden.json").read_text())


@pytest.mark.parametrize("row", TABLE["rows"], ids=lambda r: f"s{r['scenario']}-{r['prompt']}")
def test_paper_plan_unchanged(row, shared_data, tmp_path, capsys):
    responses = shared_data / "llm-responses" / f"office-s{row['scenario']}-{row['prompt']}.json"
    code = main(["plan", "--scenario", str(row["scenario"]), "--provider", "replay", "--responses", str(responses),
                 "--prompt", row["prompt"], "--seed", str(row["seed"]), "--generations", str(row["generations"]),
                 "--method", "paper", "--json", "--quiet", "--out", str(tmp_path / "run")])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["best_tree"] == row["best_tree"]
    assert float(summary["best_fitness"]).hex() == row["best_fitness"]
    assert summary["episodes"] == row["episodes"]
    assert summary["filter_episodes"] == row["filter_episodes"]
