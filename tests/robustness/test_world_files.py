"""Hostile world files: a clear ConfigError (library) or exit 2 without a traceback (CLI), in bounded time."""

import time

import pytest

from llmgpbt import ConfigError
from llmgpbt.cli import main
from llmgpbt.world import load_catalogue, make_world

CASES = {
    "not-yaml": "skills: [ {name: a",
    "a-list": "- 1\n- 2\n",
    "empty": "",
    "binary": "\x00\x01\x02",
    "no-skills": "initial: {a: true}\ngoal: {a: true}\n",
    "skills-not-a-list": "skills: 3\ninitial: {a: false}\ngoal: {a: true}\n",
    "skill-not-a-mapping": "skills: [3]\ninitial: {a: false}\ngoal: {a: true}\n",
    "initial-a-list": "skills: [{name: go, kind: action, description: go.}]\ninitial: [a]\ngoal: {a: true}\n",
    "fact-a-number": "skills: [{name: go, kind: action, description: go.}]\ninitial: {1: false}\ngoal: {1: true}\n",
    "p-fail-text": "skills: [{name: go, kind: action, description: go., p_fail: high}]\ninitial: {a: false}\n"
                   "goal: {a: true}\n",
    "seconds-nan": "skills: [{name: go, kind: action, description: go., seconds: .nan}]\ninitial: {a: false}\n"
                   "goal: {a: true}\n",
    "weights-bad": "skills: [{name: go, kind: action, description: go.}]\ninitial: {a: false}\ngoal: {a: true}\n"
                   "weights: 7\n",
    "anchors": "x: &x [1, 2]\nskills: *x\ninitial: {a: false}\ngoal: {a: true}\n",
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_library_raises_config_error(tmp_path, name):
    p = tmp_path / f"{name}.yaml"
    p.write_bytes(CASES[name].encode())
    t0 = time.monotonic()
    with pytest.raises(ConfigError) as info:
        make_world(str(p))
    assert str(p) in str(info.value)
    assert time.monotonic() - t0 < 5


@pytest.mark.parametrize("name", ["not-yaml", "binary", "initial-a-list", "p-fail-text"])
def test_cli_exit_2_without_traceback(tmp_path, capsys, name):
    p = tmp_path / f"{name}.yaml"
    p.write_bytes(CASES[name].encode())
    assert main(["evaluate", "--world", str(p), "go"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and str(p) in err


def test_not_utf8(tmp_path):
    p = tmp_path / "latin.yaml"
    p.write_bytes(b"skills: [{name: caf\xe9, kind: action, description: x}]\n")
    with pytest.raises(ConfigError, match="cannot read"):
        make_world(str(p))
    with pytest.raises(ConfigError, match="cannot read"):
        load_catalogue(p)


def test_a_huge_state_space_is_bounded(tmp_path):
    n = 40  # 2**40 states: the steps-to-goal table gives up and counts unmet goal facts instead
    facts = ", ".join(f"f{i}: false" for i in range(n))
    goal = ", ".join(f"f{i}: true" for i in range(n))
    skills = "\n".join(f"  - {{name: a{i}, kind: action, description: x., effects: {{f{i}: true}}}}" for i in range(n))
    p = tmp_path / "big.yaml"
    p.write_text(f"initial: {{{facts}}}\ngoal: {{{goal}}}\nskills:\n{skills}\n")
    t0 = time.monotonic()
    world = make_world(str(p))
    res = world.run_episode(["a0"], __import__("numpy").random.default_rng(0))
    assert res.runs[0].terms["steps_to_goal"] == n - 1
    assert time.monotonic() - t0 < 10
