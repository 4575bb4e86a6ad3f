"""The paper's GP gives exactly the runs it gave when the table was stored (tests/data/make_golden.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from llmgpbt.gp import GPParams, evolve
from llmgpbt.pipeline import WorldFitness

TABLE = json.loads((Path(__file__).parents[1] / "data" / "paper_gp_golden.json").read_text())


@pytest.mark.parametrize("row", TABLE["rows"], ids=lambda r: f"s{r['scenario']}-{r['profile']}-seed{r['seed']}")
def test_paper_gp_unchanged(row):
    fit = WorldFitness("office", {"scenario": row["scenario"], "profile": row["profile"]})
    params = GPParams(generations=row["generations"], mutation_parents=row["mutation_parents"])
    r = evolve(None, fit, params=params, rng=row["seed"], nodes=fit.nodes)
    assert " ".join(r.best_tree) == row["best_tree"]
    assert r.best_fitness.hex() == row["best_fitness"]
    assert r.episodes == row["episodes"]
    assert [[rec["episodes"], rec["best_fitness"].hex()] for rec in r.records[::10]] == row["curve"]
