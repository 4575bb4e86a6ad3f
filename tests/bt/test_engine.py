"""Unit tests of the tick rules (docs/specs.md, "Control nodes" and the action protocol) with scripted leaves."""

from llmgpbt.bt import ActionHooks, Status, TickEngine, run_ticks, tokenize


class Script:
    """Leaves whose behaviour each test sets: outcomes per action, values per condition."""

    def __init__(self, **outcomes):
        self.outcomes = outcomes  # action -> list of bools (one per execution) or bool
        self.conditions = {}
        self.resets = {}
        self.log = []

    def condition(self, name):
        return lambda: self.conditions.get(name, False)

    def action(self, name):
        def execute():
            self.log.append(("exec", name))
            o = self.outcomes.get(name, True)
            return o.pop(0) if isinstance(o, list) else o

        def start():
            self.log.append(("start", name))

        return ActionHooks(reset=lambda: self.resets.get(name, False), execute=execute, start=start)


def engine(text, leaves):
    return TickEngine(tokenize(text), leaves)


def test_two_tick_protocol_and_kept_result():
    s = Script(a=True)
    e = engine("a", s)
    assert e.tick() == Status.RUNNING
    assert s.log == [("start", "a")]
    assert e.tick() == Status.SUCCESS
    assert e.tick() == Status.SUCCESS  # result kept: no second execution
    assert s.log == [("start", "a"), ("exec", "a")]
    s.resets["a"] = True
    assert e.tick() == Status.RUNNING  # reset condition clears the result on (re)start


def test_reactive_restart_from_first_child():
    s = Script()
    e = engine("f( c? s( a b ) )", s)
    e.tick(); e.tick()  # a runs then succeeds
    s.conditions["c?"] = True
    assert e.tick() == Status.SUCCESS  # the condition is ticked first every tick


def test_halting_later_children_when_decider_changes():
    s = Script(a=[True], b=[True])
    e = engine("f( c? s( a b ) )", s)
    e.tick()  # a RUNNING
    e.tick()  # a SUCCESS, b RUNNING
    assert e.status[4] == Status.RUNNING
    s.conditions["c?"] = True
    e.tick()  # c? decides now: the sequence (and b inside it) is halted
    assert e.status[2] == Status.INVALID and e.status[4] == Status.INVALID
    s.conditions["c?"] = False
    # b was halted while RUNNING and its reset condition is false: its kept
    # RUNNING result makes it execute at once (a stale result, the benchmark's quirk)
    e.tick()
    assert s.log[-1] == ("exec", "b")


def test_no_halting_when_nobody_decides():
    s = Script(a=False, b=False)
    e = engine("f( a b )", s)
    e.tick(); e.tick(); e.tick()
    assert e.tick() == Status.FAILURE
    assert e._decider[0] == 2  # the last child is recorded


def test_parallel_threshold_and_halt():
    s = Script(a=True, b=[False], c=[True])
    e = engine("p2( a b c )", s)
    assert e.tick() == Status.RUNNING
    assert e.tick() == Status.SUCCESS  # a and c succeed, b fails: 2 of 3


def test_episode_stops_after_two_successes_or_five_failures():
    assert run_ticks(engine("s( a b )", Script())) == 4  # R, R, S, S
    assert run_ticks(engine("c?", Script())) == 5
    s = Script()
    s.conditions["c?"] = True
    assert run_ticks(engine("c?", s)) == 2
