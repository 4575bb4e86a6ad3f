"""Every registered world passes the conformance checker; the checker catches broken worlds."""

import math

import numpy as np
import pytest

from llmgpbt.bt import SkillCatalogue, Skill
from llmgpbt.world import SkillWorld, WorldCheckError, check_world, make_world, world_names

CASES = [(n, o) for n in world_names() for o in ({"scenario": 1}, {"scenario": 2})]
CASES += [("office", {"scenario": 3, "profile": "stochastic-2", "skills": "noise7"}),
          ("door", {"scenario": 2, "profile": "hard", "skills": "all"})]


@pytest.mark.parametrize("name, options", CASES)
def test_registered_worlds_conform(name, options):
    assert check_world(make_world(name, **options)) == []


class Broken(SkillWorld):
    name = "broken"
    catalogue = SkillCatalogue((Skill("go", "action", "go."), Skill("ok?", "condition", "")))

    def reset(self, rng):
        self.x = 0.0

    def go(self):
        self.x += np.random.random()  # not from self.rng: not reproducible
        return True

    def terms(self):
        return {"x": self.x, "bad": math.inf}

    def default_weights(self):
        return {"nodes": 1.0, "terms": {"x": (1.0, 1), "missing": (1.0, 1)}}


def test_checker_reports_every_problem():
    with pytest.raises(WorldCheckError) as info:
        check_world(Broken())
    text = str(info.value)
    assert "no description" in text
    assert "skill 'ok?' is not tickable" in text and "has no method 'ok'" in text
    assert "'bad' = inf is not a finite number" in text
    assert "does not report: ['missing']" in text
    assert "differ" in text
