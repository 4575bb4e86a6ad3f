"""The office world's results are bit-identical to a stored table (tests/data/make_golden.py).

Any change of a fitness value, of the completion flag, of the C fast path or
of the Python reference engine fails here.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from llmgpbt.fitness import Evaluator
from llmgpbt.world import make_world

TABLE = json.loads((Path(__file__).parents[1] / "data" / "office_fitness_golden.json").read_text())
CASES = sorted({(r[0], r[1], r[2]) for r in TABLE["rows"]})


@pytest.mark.parametrize("scenario,profile,skills", CASES)
def test_fitness_table_unchanged(scenario, profile, skills):
    ev = Evaluator(make_world("office", scenario=scenario, profile=profile, skills=skills))
    rows = [r for r in TABLE["rows"] if (r[0], r[1], r[2]) == (scenario, profile, skills)]
    assert len(rows) > 50
    for _, _, _, i, seed, score, score_done, ref, ref_done in rows:
        tokens = tuple(TABLE["trees"][i].split())
        fast = ev.score(tokens, seed)
        assert (fast[0].hex(), fast[1]) == (score, score_done), TABLE["trees"][i]
        slow = ev(tokens, np.random.default_rng(seed))
        assert (slow.fitness.hex(), slow.completed) == (ref, ref_done), TABLE["trees"][i]
