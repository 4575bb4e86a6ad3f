"""Validation with regeneration, and the fitness filter, with the scripted provider."""

from __future__ import annotations

import math

import pytest

from llmgpbt import ConfigError, ProviderError
from llmgpbt.llm import (
    Sampling,
    Threshold,
    build_prompt,
    collect_trees,
    derive_seed,
    filter_trees,
    generate_trees,
    quantile,
)
from llmgpbt.llm.testing import ScriptedProvider
from llmgpbt.world import make_world

CAT = make_world("office", scenario=1).catalogue
PROMPT = build_prompt(CAT, "Take the cube to the place table.")
GOOD = "['f(', 'cube0_placed?', 's(', 'localise', 'tuck', 'up', 'move_pick0', 'down', 'pick', ')', ')']"
GOOD2 = "['s(', 'localise', 'tuck', 'up', 'move_pick0', ')']"
TYPO = "['f(', 'cube0_placed?', 's(', 'localise', 'mvoe_pick0', 'pick', ')', ')']"
OPEN = "['f(', 'cube0_placed?', 's(', 'localise', 'pick', ')']"
PROSE = "Here is my plan:\n" + GOOD + "\nThis should work."


def test_valid_answers_need_one_request():
    prov = ScriptedProvider([GOOD, GOOD2, GOOD])
    res = generate_trees(prov, PROMPT, CAT, 3, seed=1)
    assert [c.attempts for c in res.candidates] == [1, 1, 1]
    assert res.stats.requests == 1 and res.stats.answers == 3 and res.stats.valid == 3
    req = prov.requests[0]
    assert req.n == 3 and req.temperature == 1.2 and req.top_p == 0.95
    assert req.messages == tuple(PROMPT.messages())


def test_rejected_answers_are_sent_back_with_their_problems():
    prov = ScriptedProvider([TYPO, GOOD, GOOD])  # first answer of slot 0 is bad, slot 1 fine, then slot 0 fixed
    res = generate_trees(prov, PROMPT, CAT, 2, seed=1)
    assert res.stats.requests == 2 and res.stats.answers == 3
    assert sorted(c.attempts for c in res.candidates) == [1, 2]
    follow = prov.requests[1]
    assert follow.n == 1
    roles = [m["role"] for m in follow.messages]
    assert roles == ["system", "user", "assistant", "user"]
    assert follow.messages[2]["content"] == TYPO
    feedback = follow.messages[3]["content"]
    assert "unknown node `mvoe_pick0`" in feedback and "did you mean `move_pick0`" in feedback
    assert res.stats.problems == {"unknown_node": 1}
    fixed = next(c for c in res.candidates if c.attempts == 2)
    assert fixed.rejected[0][0].kind == "unknown_node"


def test_bounded_attempts_and_problem_counts():
    # first batch [OPEN, PROSE]; slot 0 is fixed on its third answer, slot 1 never
    prov = ScriptedProvider([OPEN, PROSE, "no idea", GOOD2, "no idea", "no idea"])
    res = generate_trees(prov, PROMPT, CAT, 2, max_attempts=3, seed=5)
    assert res.stats.valid == 1 and res.stats.gave_up == 1
    assert res.stats.answers == 6 and res.stats.requests == 5 and prov.remaining == 0
    assert res.stats.problems == {"unclosed": 1, "no_tree": 3, "extra_text": 1}
    assert res.stats.attempts == {3: 1}
    assert res.candidates[0].tokens[0] == "s("
    # the conversation of a third attempt holds both earlier answers
    third = prov.requests[2]
    assert [m["role"] for m in third.messages] == ["system", "user", "assistant", "user", "assistant", "user"]
    assert third.messages[2]["content"] == OPEN and third.messages[4]["content"] == "no idea"
    assert "no behaviour tree found" in third.messages[5]["content"]


def test_gives_up_after_max_attempts():
    prov = ScriptedProvider(["I do not know."] * 10)
    res = generate_trees(prov, PROMPT, CAT, 1, max_attempts=4)
    assert res.candidates == () and res.stats.gave_up == 1
    assert res.stats.answers == 4 and res.stats.rejected_answers == 4
    assert res.stats.problems == {"no_tree": 4}


def test_lenient_accepts_prose():
    res = generate_trees(ScriptedProvider([PROSE]), PROMPT, CAT, 1, allow_prose=True)
    assert res.candidates[0].attempts == 1


def test_seeds_are_derived_and_reproducible():
    a, b = ScriptedProvider([TYPO, GOOD]), ScriptedProvider([TYPO, GOOD])
    generate_trees(a, PROMPT, CAT, 1, seed=9)
    generate_trees(b, PROMPT, CAT, 1, seed=9)
    assert [r.seed for r in a.requests] == [r.seed for r in b.requests]
    assert a.requests[0].seed != a.requests[1].seed
    assert derive_seed(None, 1) is None and derive_seed(1, "x") != derive_seed(2, "x")


def test_sampling_and_grammar_reach_the_provider():
    prov = ScriptedProvider([GOOD])
    generate_trees(prov, PROMPT, CAT, 1, sampling=Sampling(0.7, 0.5, 99, 'root ::= "x"'))
    r = prov.requests[0]
    assert (r.temperature, r.top_p, r.max_tokens, r.grammar) == (0.7, 0.5, 99, 'root ::= "x"')


def test_provider_errors_propagate():
    with pytest.raises(ProviderError, match="exhausted"):
        generate_trees(ScriptedProvider([]), PROMPT, CAT, 1)


# ---------------------------------------------------------------- filter


def _fake_eval(table):
    calls = []

    def evaluate(tokens):
        calls.append(tuple(tokens))
        return table[len(tokens)]

    evaluate.calls = calls
    return evaluate


def test_threshold_parsing():
    assert Threshold.parse("-30").value == -30
    assert Threshold.parse("q0.75").quantile == 0.75
    assert Threshold.parse("75%").quantile == 0.75
    assert Threshold.parse(None).cutoff([1, 2]) == -math.inf
    assert Threshold.parse("none").value is None
    with pytest.raises(ConfigError, match="expected a fitness"):
        Threshold.parse("high")
    with pytest.raises(ConfigError):
        Threshold.parse("q1.5")


def test_quantile_matches_linear_interpolation():
    assert quantile([1, 2, 3, 4], 0.5) == 2.5
    assert quantile([5], 0.9) == 5
    assert quantile([0, 10], 0.25) == 2.5


def test_filter_absolute_and_quantile():
    ev = _fake_eval({11: (-20.0, True), 6: (-500.0, False)})
    trees = [eval_tokens(GOOD), eval_tokens(GOOD2), eval_tokens(GOOD)]
    res = filter_trees(trees, ev, Threshold(value=-30))
    assert [t.fitness for t in res.accepted] == [-20.0, -20.0] and len(res.rejected) == 1
    assert res.stats.evaluations == 2  # duplicates evaluated once
    assert res.stats.rate == pytest.approx(2 / 3)
    q = filter_trees(trees, ev, Threshold(quantile=0.9), episodes_per_evaluation=3)
    assert len(q.accepted) == 2 and q.stats.episodes == 6


def eval_tokens(text):
    from llmgpbt.bt import tokenize

    return tokenize(text)


def test_collect_until_n_accepted():
    # round 1: two answers, one fit; round 2: one more answer, fit
    prov = ScriptedProvider([GOOD, GOOD2, GOOD])
    ev = _fake_eval({11: (-20.0, True), 6: (-500.0, False)})
    res = collect_trees(prov, PROMPT, CAT, ev, 2, threshold=Threshold(value=-30), seed=0)
    assert len(res.accepted) == 2 and res.rounds == 2
    stats = res.to_stats()
    assert stats["answers"] == 3 and stats["acceptance"]["accepted"] == 2
    assert stats["acceptance"]["evaluated"] == 3 and stats["episodes"] == 2
    assert prov.requests[0].seed != prov.requests[1].seed


def test_collect_stops_at_budget_and_reports():
    prov = ScriptedProvider([GOOD2] * 50)
    ev = _fake_eval({6: (-500.0, False)})
    res = collect_trees(prov, PROMPT, CAT, ev, 3, threshold=Threshold(value=-30), budget=7)
    assert res.accepted == () and res.to_stats()["answers"] == 7
    assert res.to_stats()["acceptance"]["rate"] == 0.0


def test_collect_keeps_the_best_n():
    prov = ScriptedProvider([GOOD2, GOOD, GOOD2])
    ev = _fake_eval({11: (-20.0, True), 6: (-50.0, False)})
    res = collect_trees(prov, PROMPT, CAT, ev, 2, batch_size=3)
    assert [t.fitness for t in res.accepted] == [-20.0, -50.0]
    assert res.accepted[0].to_dict() == {"tree": "f( cube0_placed? s( localise tuck up move_pick0 down pick ) )",
                                         "fitness": -20.0, "completed": True}


def test_collect_with_regeneration_counts_everything():
    prov = ScriptedProvider([TYPO, GOOD, "prose " + GOOD, GOOD])
    ev = _fake_eval({11: (-20.0, True)})
    res = collect_trees(prov, PROMPT, CAT, ev, 2, threshold=Threshold(value=-30))
    st = res.to_stats()
    assert st["problems"] == {"extra_text": 1, "unknown_node": 1}
    assert st["attempts"]["per_valid_tree"] == {"1": 1, "3": 1}
    assert st["answers"] == 4 and len(res.accepted) == 2


def test_quantile_is_over_every_valid_tree_so_far():
    prov = ScriptedProvider([GOOD, GOOD2, GOOD2, GOOD2, GOOD2])
    ev = _fake_eval({11: (-20.0, True), 6: (-500.0, False)})
    res = collect_trees(prov, PROMPT, CAT, ev, 3, threshold=Threshold(quantile=0.9), budget=5)
    # a lone later tree is not accepted just because it is the best of its own one-tree batch
    assert len(res.accepted) == 1 and res.accepted[0].fitness == -20.0
    assert res.to_stats()["answers"] == 5


# ---------------------------------------------------------------- time limit, progress, copies


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_sequential_provider_is_asked_one_answer_at_a_time():
    prov = ScriptedProvider([GOOD, GOOD2, GOOD], sequential=True)
    res = generate_trees(prov, PROMPT, CAT, 3, seed=1)
    assert [r.n for r in prov.requests] == [1, 1, 1] and len(res.candidates) == 3
    assert len({r.seed for r in prov.requests}) == 3  # each answer its own sample
    again = ScriptedProvider([GOOD, GOOD2, GOOD], sequential=True)
    generate_trees(again, PROMPT, CAT, 3, seed=1)
    assert [r.seed for r in again.requests] == [r.seed for r in prov.requests]


def test_time_limit_stops_asking_and_keeps_the_trees_so_far():
    clock = FakeClock()

    def answer(request):
        clock.now += 4.0  # every answer takes 4 s
        return [GOOD2 if len(prov.requests) % 2 else GOOD]

    prov = ScriptedProvider(answer, sequential=True)
    events = []
    res = collect_trees(prov, PROMPT, CAT, lambda t: (-float(len(t)), False), 30, seed=0, seconds=10,
                        on_answer=events.append, clock=clock)
    assert len(prov.requests) == 3 and len(res.accepted) == 3  # at 0, 4 and 8 s; not at 12 s
    assert res.timed_out and res.to_stats()["timed_out"] is True
    assert [e.answers for e in events] == [1, 2, 3] and events[-1].valid == 3
    assert [e.fitness for e in events] == [-6.0, -11.0, -6.0] and {e.best_fitness for e in events} == {-6.0}
    assert events[-1].wanted == 30 and events[-1].elapsed == 12.0 and events[-1].seconds == 10
    assert events[1].describe() == "answer 2/30: valid (-11.00); 2 valid, best -6.00; 8.0 s of 10 s"


def test_a_request_cut_by_the_provider_ends_the_phase():
    from llmgpbt.llm import DeadlineExceeded

    prov = ScriptedProvider([GOOD, DeadlineExceeded("time is up"), GOOD2], sequential=True)
    res = collect_trees(prov, PROMPT, CAT, lambda t: (-1.0, False), 3, seed=0, seconds=60)
    assert len(res.accepted) == 1 and res.timed_out and res.rounds == 1
    # the request carries the deadline (monotonic time) for providers that can stop mid-answer
    assert prov.requests[0].deadline is not None


def test_without_time_limit_nothing_times_out():
    res = collect_trees(ScriptedProvider([GOOD]), PROMPT, CAT, lambda t: (-1.0, False), 1, seed=0)
    assert not res.timed_out and res.generation.requests == 1


def test_rejected_answers_are_reported_with_their_problem_kinds():
    events = []
    collect_trees(ScriptedProvider([TYPO, GOOD]), PROMPT, CAT, lambda t: (-3.0, True), 1, seed=0,
                  on_answer=events.append)
    assert [(e.fitness, e.problems) for e in events] == [(None, ("unknown_node",)), (-3.0, ())]
    assert events[0].describe().startswith("answer 1/1: rejected (unknown_node); 0 valid, no valid tree yet")


@pytest.mark.parametrize("bad", [0, -3, 1.5])
def test_batch_size_is_checked(bad):
    with pytest.raises(ConfigError, match="batch size"):
        collect_trees(ScriptedProvider([GOOD]), PROMPT, CAT, lambda t: (0.0, False), 1, batch_size=bad)


@pytest.mark.parametrize("bad", [0, -1.0, math.inf, math.nan])
def test_time_limit_is_checked(bad):
    with pytest.raises(ConfigError, match="time limit"):
        collect_trees(ScriptedProvider([GOOD]), PROMPT, CAT, lambda t: (0.0, False), 1, seconds=bad)


def test_a_copy_of_the_format_example_is_rejected():
    from llmgpbt.llm import COPIED_EXAMPLE, check_answer

    # the recorded prompt style: an example made of the catalogue's own skills
    old_style = build_prompt(CAT, "Take the cube to the place table.", example=("have_block?", "pick"))
    assert old_style.examples == (("f(", "have_block?", "pick", ")"),)
    copy = "['f(', 'have_block?', 'pick', ')']"
    tokens, problems = check_answer(copy, CAT, copies=old_style.examples)
    assert [p.kind for p in problems] == [COPIED_EXAMPLE]
    res = generate_trees(ScriptedProvider([copy, GOOD]), old_style, CAT, 1)
    assert len(res.candidates) == 1 and res.candidates[0].attempts == 2
    assert res.stats.problems == {COPIED_EXAMPLE: 1}
    # the illustration example (the embedded model's) names no skill: it cannot even be a valid answer
    (example,) = build_prompt(CAT, "Take the cube to the place table.", example="illustration").examples
    assert not set(example) & set(CAT.names)
