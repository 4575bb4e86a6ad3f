"""The episode loop over any tick function, and the kept-result rule of actions."""

import random

import pytest

from llmgpbt import ConfigError
from llmgpbt.bt import (
    EPISODE_LIMITS, MAX_FAILURES, MAX_TICKS, SUCCESS_STREAK, ActionHooks, EpisodeLimits, KeptAction, Status,
    TickEngine, is_condition_name, is_valid_tokens, leaf, random_tokens, run_ticks, split_leaves, tick_episode,
    validate_tokens, Action, Condition,
)

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


def script(*statuses):
    it = iter(statuses)
    return lambda: next(it)


def test_limits_are_the_benchmarks():
    assert (MAX_TICKS, MAX_FAILURES, SUCCESS_STREAK) == (60, 5, 2)
    assert EPISODE_LIMITS == EpisodeLimits(60, 5, 2)


@pytest.mark.parametrize("statuses, ticks", [
    ((S, S), 2),
    ((S, R, S, F, S, S), 6),
    ((F,) * 5, 5),
    ((F, S, F, R, F, F, S, F), 8),
    ((R,) * 100, 60),
    ((S, R) * 50, 60),
])
def test_tick_episode_ends_by_the_rules(statuses, ticks):
    out = tick_episode(script(*statuses))
    assert out == statuses[:ticks]


def test_tick_episode_custom_limits_and_run_ticks_agree():
    assert tick_episode(script(*(R,) * 10), EpisodeLimits(max_ticks=3)) == (R, R, R)
    assert tick_episode(script(S, S, S, S), EpisodeLimits(success_streak=3)) == (S, S, S)

    class Leaves:
        def condition(self, name):
            return lambda: True

    engine = TickEngine(("s(", "ok?", ")"), Leaves())  # SUCCESS on every tick
    assert run_ticks(engine) == SUCCESS_STREAK
    assert run_ticks(TickEngine(("s(", "ok?", ")"), Leaves()), 60, 5, 4) == 4


class Hooks:
    def __init__(self, reset=True, ok=True):
        self.log = []
        self.reset_value, self.ok = reset, ok

    def hooks(self):
        return ActionHooks(reset=lambda: self.log.append("reset") or self.reset_value,
                           execute=lambda: self.log.append("execute") or self.ok,
                           start=lambda: self.log.append("start"),
                           after=lambda: self.log.append("after"))


def test_kept_action_two_tick_protocol():
    h = Hooks()
    a = KeptAction(h.hooks())
    assert a.tick(running=False) == R and h.log == ["reset", "start"]
    assert a.tick(running=True) == S and h.log[2:] == ["execute", "after"]


def test_kept_result_is_returned_again_until_the_reset_condition_holds():
    h = Hooks(reset=False, ok=False)
    a = KeptAction(h.hooks())
    a.result = None
    assert a.tick(False) == R
    assert a.tick(True) == F
    h.log.clear()
    assert a.tick(False) == F and h.log == ["reset"]  # kept: the skill does not run
    h.reset_value = True
    assert a.tick(False) == R and h.log[1:] == ["reset", "start"]


def test_halted_while_running_runs_at_the_next_start():
    h = Hooks(reset=False)
    a = KeptAction(h.hooks())
    assert a.tick(False) == R  # first start: nothing kept
    h.log.clear()
    assert a.tick(False) == S and h.log == ["reset", "execute", "after"]


def test_leaf_name_rule():
    assert is_condition_name("a?") and not is_condition_name("a")
    assert leaf("a?") == Condition("a?") and leaf("a") == Action("a")


def test_random_tokens_valid_and_parallels():
    leaves = split_leaves(["a", "b", "c", "x?", "y?"])
    rng = random.Random(4)
    seen_parallel = False
    for n in range(1, 12):
        for _ in range(20):
            t = random_tokens(n, leaves, rng)
            assert is_valid_tokens(t, leaves.known) and sum(x != ")" for x in t) == n
            p = random_tokens(n, leaves, rng, p_parallel=0.9)
            assert validate_tokens(p) == []
            seen_parallel |= any(x.startswith("p") and x.endswith("(") for x in p)
    assert seen_parallel


def test_random_tokens_same_draws_for_random_and_numpy_style_generators():
    import numpy as np

    leaves = split_leaves(["a", "b", "x?"])
    t = random_tokens(7, leaves, np.random.default_rng(1))
    assert t == random_tokens(7, leaves, np.random.default_rng(1))


@pytest.mark.parametrize("n", [0, -1, 100_000])
def test_random_tokens_size_bounds(n):
    with pytest.raises(ConfigError, match="between 1 and"):
        random_tokens(n, split_leaves(["a"]), random.Random(0))


def test_split_leaves_needs_an_action():
    with pytest.raises(ConfigError, match="at least one action"):
        split_leaves(["x?"])
