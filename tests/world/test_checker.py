"""The world checker: its parts, and the "is the goal reachable?" warning."""

import warnings

import pytest

from llmgpbt.bt import Skill, SkillCatalogue
from llmgpbt.world import (
    SkillWorld,
    WorldCheckError,
    WorldCheckWarning,
    check_goal_reachable,
    check_world,
    make_world,
)
from llmgpbt.world._checker import check_catalogue, check_episode_result, check_interface, check_weights

KETTLE = SkillCatalogue((Skill("switch_on", "action", "switch the kettle on."),
                         Skill("boiling?", "condition", "the water boils.")))


class Kettle(SkillWorld):
    name = "kettle"
    catalogue = KETTLE

    def reset(self, rng):
        self.kettle_on = False

    def switch_on(self):
        self.kettle_on = self.sets_kettle
        return True

    sets_kettle = True

    def is_boiling(self):
        return self.kettle_on

    def terms(self):
        return {"on": float(self.kettle_on)}

    def completed(self):
        return self.kettle_on

    def default_weights(self):
        return {"nodes": 0.5, "terms": {"on": (1.0, 1)}, "incomplete": 10.0}


class NeverBoils(Kettle):
    sets_kettle = False  # the docs' old bug: switch_on never sets kettle_on


def test_a_good_world_passes_silently():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_world(Kettle()) == []


def test_unreachable_goal_warns():
    with pytest.warns(WorldCheckWarning, match="is the goal reachable"):
        assert check_world(NeverBoils()) == []
    assert "no tree completed" in check_goal_reachable(NeverBoils(), tries=20)


def test_given_trees_count_as_reachability():
    class Hard(Kettle):
        """Only a tree of twenty switch_on in a row completes (random trees are smaller)."""

        def reset(self, rng):
            self.kettle_on, self.n = False, 0

        def switch_on(self):
            self.n += 1
            self.kettle_on = self.n >= 20
            return True

    tree = "s( " + " ".join(["switch_on"] * 20) + " )"
    assert check_goal_reachable(Hard(), tries=20) is not None
    assert check_goal_reachable(Hard(), [tree], tries=20) is None


def test_parts():
    assert check_catalogue("nope") == ["`catalogue` must be a SkillCatalogue, not str"]
    assert check_catalogue(SkillCatalogue((Skill("a?", "condition", "x"),))) == ["the catalogue has no action"]
    assert check_weights(Kettle())[0] == []
    problems, weights = check_weights(type("W", (), {"default_weights": lambda self: {"terms": {}}})())
    assert weights is None and "'nodes'" in problems[0]
    assert "at least one run" in check_episode_result(None, "x")[0]
    assert any("subclass llmgpbt.world.World" in p for p in check_interface(object()))


def test_bad_reference_tree_is_a_problem():
    from llmgpbt.world import Reference

    class BadRef(Kettle):
        def reference(self):
            return Reference(float("nan"), (("typo", "s( switch_onn )"),))

    with pytest.raises(WorldCheckError) as info:
        check_world(BadRef())
    text = str(info.value)
    assert "best_fitness must be None or finite" in text and "reference tree 'typo'" in text


def test_registered_and_packaged_worlds_have_a_reachable_goal():
    from pathlib import Path

    import llmgpbt.world

    tea = Path(llmgpbt.world.__file__).with_name("examples") / "tea.yaml"
    for world in (make_world("office", scenario=2), make_world("door", scenario=2), make_world(str(tea))):
        assert check_goal_reachable(world) is None, world.name
