"""The world interface: documented defaults, each world's own members, the office reference."""

import re
from pathlib import Path

import numpy as np
import pytest

from llmgpbt.bt import SkillCatalogue, Skill, is_valid_tokens, tokenize
from llmgpbt.fitness import Evaluator
from llmgpbt.world import EpisodeResult, Reference, Run, SkillWorld, World, make_world

SRC = Path(__file__).parents[2] / "src" / "llmgpbt"


class Minimal(World):
    """Only what a world must implement: everything else is a default."""

    name = "minimal"
    catalogue = SkillCatalogue((Skill("go", "action", "go."), Skill("there?", "condition", "arrived.")))
    options = {}

    def run_episode(self, tokens, rng):
        return EpisodeResult((Run({"x": float(rng.random())}, "go" in tokens, 1),))

    def default_weights(self):
        return {"nodes": 1.0, "terms": {"x": (1.0, 1)}}


def test_defaults():
    w = Minimal()
    assert isinstance(w, World)
    assert w.default_task is None and w.robot_description is None
    assert w.known_nodes == frozenset({"go", "there?"})
    assert w.reference() == Reference() and w.reference().best_fitness is None
    assert w.run_seeded(["go"], 7) == w.run_episode(["go"], np.random.default_rng(7))
    assert w.render_top_view()[:8] == b"\x89PNG\r\n\x1a\n"


def test_skillworld_is_a_world():
    assert World in SkillWorld.__mro__
    door = make_world("door")
    assert isinstance(door, World) and door.default_task.startswith("Get into the room")
    assert door.robot_description and door.known_nodes == frozenset(door.catalogue.names)


def test_reference_tree_lookup():
    ref = Reference(-1.0, (("a", "go"),), "here")
    assert ref.tree("a") == "go"
    with pytest.raises(KeyError, match="known: a"):
        ref.tree("b")


@pytest.mark.parametrize("scenario, within", [(1, 0.2), (2, 1.2), (3, 0.2)])
def test_office_reference_trees_complete_and_come_near_the_best_known(scenario, within):
    world = make_world("office", scenario=scenario)
    ref = world.reference()
    assert ref.best_fitness is not None and ref.source
    ev = Evaluator(world)
    best = -np.inf
    for name, text in ref.trees:
        tokens = tokenize(text)
        assert is_valid_tokens(tokens, world.known_nodes), name
        fit, done = ev.score(tokens, 0)
        if name != "never-moves":
            assert done, name
            best = max(best, fit)
    # the best known fitness is a lucky episode (scenario 2: of a run whose tree is not stored)
    assert ref.best_fitness - within < best <= ref.best_fitness


def test_office_reference_points_of_the_benchmark():
    ev = Evaluator(make_world("office"))
    ref = make_world("office").reference()
    assert -15.1 < ev.score(tokenize(ref.tree("optimum")), 0)[0] < -14.9
    assert -99.5 < ev.score(tokenize(ref.tree("no-guard")), 0)[0] < -97
    fit, done = ev.score(tokenize(ref.tree("never-moves")), 0)
    assert fit < -700 and not done


def test_office_best_known_scenario_1_is_reproduced():
    """Scenario 1's figure is the best of seeds 0-1999 of the optimum tree (docs/office-world.md)."""
    world = make_world("office")
    tokens = tokenize(world.reference().tree("optimum"))
    ev = Evaluator(world)
    assert max(ev.score(tokens, s)[0] for s in range(2000)) == world.reference().best_fitness


def test_office_members():
    w = make_world("office", scenario=2, skills="minimal")
    assert "move_rand_3" in w.known_nodes and "move_rand_3" not in w.catalogue
    assert w.default_task.startswith("The cube is on one of the pick tables")
    assert "mobile manipulator" in w.robot_description
    assert "deterministic" in make_world("office", profile="stochastic-1").reference().source


def test_no_probes_of_the_world_interface():
    """The interface is attribute access: no getattr probes of its members, no office branches outside world/office."""
    members = "run_seeded|known_nodes|default_task|robot_description|render_top_view|reference"
    probe = re.compile(rf"getattr\(\s*\w+\s*,\s*[\"']({members})[\"']")
    office = re.compile(r"""==\s*["']office["']|["']office["']\s*==""")
    found = []
    for path in SRC.rglob("*.py"):
        text = path.read_text()
        rel = path.relative_to(SRC).as_posix()
        found += [f"{rel}: {m.group(0)}" for m in probe.finditer(text)]
        if not rel.startswith("world/office/"):
            found += [f"{rel}: {m.group(0)}" for m in office.finditer(text)]
    assert not found, found


def test_export_draws_no_world():
    text = (SRC / "export" / "_render.py").read_text()
    assert "world.office" not in text and "_geometry" not in text
