"""The `llmgpbt evaluate` command a summary prints parses back to the same tree, world options, seed, episodes."""

import shlex

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from llmgpbt import ConfigError
from llmgpbt.cli._common import world_options
from llmgpbt.cli._main import build_parser
from llmgpbt.cli._summary import evaluate_command, search_option_errors

PARSER = build_parser()
names = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=8).filter(
    lambda k: k not in ("scenario", "profile", "skills"))
words = st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc")), min_size=1, max_size=12).filter(
    lambda t: t.strip() == t and not t.startswith("-"))
values = st.one_of(st.integers(-5, 5), words, st.booleans(), st.lists(st.integers(0, 3), max_size=3),
                   st.sampled_from(["1", "true", "null", "[1]", '"x"']))


@settings(max_examples=100, deadline=None)
@given(tree=words, world=st.sampled_from(["office", "door", "my.module:World"]),
       flags=st.fixed_dictionaries({}, optional={"scenario": st.integers(1, 3), "profile": words, "skills": words}),
       others=st.dictionaries(names, values, max_size=3), seed=st.integers(0, 2**63 - 1),
       episodes=st.integers(1, 1000))
def test_the_printed_command_parses_back_to_the_same_settings(tree, world, flags, others, seed, episodes):
    options = {**flags, **others}
    argv = shlex.split(evaluate_command(tree, world, options, seed, episodes))
    assert argv[:2] == ["llmgpbt", "evaluate"]
    args = PARSER.parse_args(argv[1:])
    assert (args.tree, args.world, args.seed, args.episodes) == (tree, world, seed, episodes)
    assert world_options(args) == options


def test_paper_settings_with_another_method_are_named():
    search_option_errors("paper", {"--generations": 5})
    search_option_errors("refine", {"--generations": None})
    with pytest.raises(ConfigError, match="--generations, --patience: setting"):
        search_option_errors("refine", {"--generations": 5, "--patience": 0})
