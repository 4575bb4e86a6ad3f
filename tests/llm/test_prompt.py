"""Prompts built from the skill catalogue."""

from __future__ import annotations

import json

import pytest

from llmgpbt import ConfigError, Problem, UnknownNameError
from llmgpbt.bt import Skill, SkillCatalogue, tokenize
from llmgpbt.llm import Image, build_prompt, feedback_message, system_message
from llmgpbt.world import make_world

ROBOT = ("a mobile manipulator robot (a TIAGo-like robot with a wheeled base, a head camera and one arm) "
         "working in an office")


@pytest.mark.parametrize("name,scenario", [("office-s1-minimal", 1), ("office-s2-minimal", 2)])
def test_minimal_matches_recorded_style(responses_dir, name, scenario):
    recorded = json.loads((responses_dir / f"{name}.json").read_text())
    mine = system_message(make_world("office", scenario=scenario).catalogue, "minimal", robot=ROBOT,
                          example=("have_block?", "pick"))
    assert mine == recorded["system"]


def test_every_skill_and_description_is_listed():
    cat = make_world("office", scenario=2, skills="noise7").catalogue
    text = system_message(cat, "minimal")
    for s in cat:
        assert f"- {s.name}: {s.description}" in text
    assert "Robot facts" not in text
    assert text.index("Actions (") < text.index("Conditions (")


def test_detailed_adds_catalogue_facts_deduplicated():
    cat = make_world("office", scenario=2).catalogue
    text = system_message(cat, "detailed")
    facts = list(cat.facts) + [f for s in cat for f in s.facts]
    assert len(set(facts)) < len(facts)  # the office skills share facts
    for f in set(facts):
        assert text.count(f) == 1
    assert text.index("Robot facts:") < text.index("Output format:")


def test_facts_come_from_the_catalogue_only():
    cat = SkillCatalogue(
        (Skill("open_door", "action", "open the door.", ("The door opens only when unlocked.",)),
         Skill("unlock", "action", "unlock the door.", ("The door opens only when unlocked.",)),
         Skill("door_open?", "condition", "the door is open.")),
        facts=("The robot starts outside.",),
    )
    text = system_message(cat, "detailed", robot="a door robot")
    assert text.startswith("You are the task planner of a door robot.")
    assert "Robot facts: The robot starts outside. The door opens only when unlocked.\n" in text
    for word in ("cube", "office", "table", "TIAGo", "localise"):
        assert word not in text
    assert "['f(', 'door_open?', 'open_door', ')']" in text
    # the illustration example (for models that copy it) names no skill of the catalogue
    text = system_message(cat, "detailed", example="illustration")
    assert "['f(', 'light_on?', 'switch_on', ')']" in text and "not skills of this robot" in text


def test_no_solution_tree_in_the_prompt():
    """The only example is a two-leaf fragment, never a tree of the task."""
    cat = make_world("office", scenario=1).catalogue
    for variant in ("minimal", "detailed"):
        p = build_prompt(cat, "Take the cube to the place table.", variant=variant)
        lists = [seg for seg in p.system.split("[")[1:]]
        assert len(lists) == 1
        assert len(tokenize("[" + lists[0].split("]")[0] + "]")) == 4


def test_user_message_and_image_part(shared_data):
    png = (shared_data / "office-top-view.png").read_bytes()
    p = build_prompt(make_world("office").catalogue, "  Fetch the cube.  ", image=png)
    system, user = p.messages()
    assert system == {"role": "system", "content": p.system}
    assert user["role"] == "user"
    assert user["content"][0] == {"type": "text", "text": "Fetch the cube."}
    assert user["content"][1]["image_url"]["url"].startswith("data:image/png;base64,iVBOR")
    no_image = build_prompt(make_world("office").catalogue, "Fetch the cube.")
    assert no_image.messages()[1] == {"role": "user", "content": "Fetch the cube."}


def test_image_types_and_errors():
    assert Image.from_bytes(b"\xff\xd8\xff\xe0rest").mime == "image/jpeg"
    with pytest.raises(ConfigError, match="not a PNG"):
        Image.from_bytes(b"hello")


def test_bad_options():
    cat = make_world("office").catalogue
    with pytest.raises(UnknownNameError, match="did you mean `detailed`"):
        system_message(cat, "detailled")
    with pytest.raises(ConfigError, match="task is empty"):
        build_prompt(cat, "   ")
    with pytest.raises(UnknownNameError):
        system_message(cat, example=("have_blok?", "pick"))


def test_compact_form_prompt():
    text = system_message(make_world("office").catalogue, form="compact")
    assert "f( have_block? localise )" in text and "Answer with the tree only." in text
    text = system_message(make_world("office").catalogue, form="compact", example="illustration")
    assert "f( door_open? open_door )" in text


def test_feedback_lists_every_problem():
    probs = [Problem("unknown_node", "unknown node `mvoe` (not a skill) (did you mean `move_place`?)", 3, "mvoe"),
             Problem("unclosed", "`f(` opened at token 0 is never closed: expected `)`", 9)]
    text = feedback_message(probs)
    assert "2 problem(s)" in text
    assert "token 3 ('mvoe'): unknown node" in text and "did you mean `move_place`?" in text
    assert "never closed" in text and "Python list of strings" in text
    many = feedback_message([probs[0]] * 30, limit=5)
    assert "and 25 more" in many


def test_prompt_signature_reads_variant_and_skills(responses_dir):
    from llmgpbt.llm import prompt_signature

    cat = make_world("office", scenario=1).catalogue
    for variant in ("minimal", "detailed"):
        assert prompt_signature(system_message(cat, variant)) == (variant, tuple(s.name for s in cat))
        recorded = json.loads((responses_dir / f"office-s1-{variant}.json").read_text())["system"]
        assert prompt_signature(recorded) == (variant, tuple(s.name for s in cat))


def test_examples_of_the_prompt_are_its_token_lists():
    cat = make_world("office").catalogue
    assert build_prompt(cat, "x").examples == (("f(", "have_block?", "localise", ")"),)
    assert build_prompt(cat, "x", example="illustration").examples == (("f(", "door_open?", "open_door", ")"),)
    assert build_prompt(cat, "x", form="compact", example="illustration").examples == (
        ("f(", "door_open?", "open_door", ")"),)


def test_providers_choose_the_example():
    from llmgpbt.llm import LocalProvider, prompt_example
    from llmgpbt.llm.testing import ScriptedProvider

    assert prompt_example(LocalProvider) == "illustration"
    assert prompt_example(ScriptedProvider([])) == "skills"
    with pytest.raises(UnknownNameError):
        build_prompt(make_world("office").catalogue, "x", example="verbatim")


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@given(st.text(alphabet=st.sampled_from(list("[]()', sf?ab-\n")), max_size=300))
@settings(max_examples=300, deadline=None)
def test_example_tokens_and_signature_never_fail_on_any_text(text):
    from llmgpbt.llm import example_tokens, prompt_signature

    for tokens in example_tokens(text):
        assert tokens and all(isinstance(t, str) for t in tokens)
    variant, skills = prompt_signature(text)
    assert variant in ("minimal", "detailed") and isinstance(skills, tuple)
