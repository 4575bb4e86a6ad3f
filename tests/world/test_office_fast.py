"""The compiled office evaluator (_fast.c) agrees exactly with the Python reference.

Every comparison is exact (``==`` on floats): same SplitMix64 stream, same
order of draws, same floating-point operations.  Trees are the reference
trees, every single-leaf tree, thousands of random valid trees (with
Parallel nodes), mutants of the reference trees (they reach picks, places
and failures far more often than random trees) and hypothesis-built trees.
"""

from __future__ import annotations

import random
import sys
from array import array

import pytest

from llmgpbt.bt import SEQUENCE, FALLBACK, CLOSE, is_valid_tokens, tokenize_compact, validate_tokens
from llmgpbt.fitness import Evaluator
from llmgpbt.world.office import ALL_SKILLS, PROFILES, OfficeWorld
from llmgpbt.world.office._codes import LEAF_NAMES, encode

_fast = pytest.importorskip("llmgpbt.world.office._fast")

from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

SCENARIOS = (1, 2, 3)
PROFILE_NAMES = tuple(PROFILES)  # deterministic, stochastic-1, -2, -3

T1 = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"
T1_UNGUARDED = "s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place )"
T2 = ("f( task_done? s( localise f( have_block? s( tuck up f( table0_visited? s( move_pick0 down pick ) ) "
      "f( have_block? table1_visited? s( up move_pick1 down pick ) ) f( have_block? s( up move_pick2 down pick ) ) ) ) "
      "up move_place down place ) )")
T3 = ("s( localise f( cube0_placed? s( up f( have_block? s( tuck move_pick0 down pick ) ) up move_place down place ) ) "
      "f( cube1_placed? s( up f( have_block? s( tuck move_pick1 down pick ) ) up move_place down place ) ) "
      "f( cube2_placed? s( up f( have_block? s( tuck move_pick2 down pick ) ) up move_place down place ) ) )")
NEVER_MOVES = "s( localise tuck down pick )"
PARALLEL_TREE = "f( task_done? p2( localise up tuck ) s( f( have_block? s( move_pick0 down pick ) ) up move_place down place ) )"
REFERENCE_TREES = (T1, T1_UNGUARDED, T2, T3, NEVER_MOVES, PARALLEL_TREE)

CONDITIONS = tuple(n for n in LEAF_NAMES if n.endswith("?"))
ACTIONS = tuple(n for n in LEAF_NAMES if not n.endswith("?"))

_WORLDS: dict = {}


def worlds(scenario: int, profile: str) -> tuple[OfficeWorld, OfficeWorld]:
    key = (scenario, profile)
    if key not in _WORLDS:
        _WORLDS[key] = (OfficeWorld(scenario, profile, skills="all", engine="c"),
                        OfficeWorld(scenario, profile, skills="all", engine="python"))
    return _WORLDS[key]


def assert_agree(tokens, scenario: int, profile: str, seed: int):
    c, py = worlds(scenario, profile)
    rc = c.run_seeded(tokens, seed)
    rp = py.run_seeded(tokens, seed)
    assert len(rc.runs) == len(rp.runs) == (3 if scenario == 2 else 1)
    for a, b in zip(rc.runs, rp.runs):
        # exact, bit for bit (== on every float term)
        assert a.terms == b.terms, (tokens, scenario, profile, seed, a.terms, b.terms)
        assert list(a.terms) == list(b.terms)
        assert all(type(v) is float for v in a.terms.values())
        assert a.completed == b.completed, (tokens, scenario, profile, seed)
        assert a.ticks == b.ticks, (tokens, scenario, profile, seed, a.ticks, b.ticks)
    return rp


# -- random valid trees ---------------------------------------------------

def random_tree(rnd: random.Random, max_depth: int = 5, p_parallel: float = 0.12) -> list[str]:
    """A random valid tree (docs/specs.md, "Tree validity") over every office skill, with Parallel nodes."""
    out: list[str] = []

    def leaf(kind: str) -> str:
        return rnd.choice(CONDITIONS if kind == "cond" else ACTIONS)

    def control(parent: str | None, depth: int) -> None:
        r = rnd.random()
        if r < p_parallel:
            opener = rnd.choice(("p1(", "p2("))
        else:
            options = [t for t in (SEQUENCE, FALLBACK) if t != parent]
            opener = rnd.choice(options)
        n = rnd.randint(2 if opener == "p2(" else 1, 5)
        out.append(opener)
        prev = None
        for k in range(n):
            last = k == n - 1
            x = rnd.random()
            if depth < max_depth and x < 0.3:
                control(opener, depth + 1)
                prev = None
            elif not last and x < 0.6:
                c = leaf("cond")
                while c == prev:
                    c = leaf("cond")
                out.append(c)
                prev = c
            else:
                out.append(leaf("act"))
                prev = None
        out.append(CLOSE)

    if rnd.random() < 0.03:
        return [leaf("act" if rnd.random() < 0.7 else "cond")]
    control(None, 1)
    return out


def mutate(rnd: random.Random, tokens: list[str], n: int = 3) -> list[str]:
    """Leaf swaps / deletions / insertions on a (good) tree; only valid results are returned."""
    for _ in range(50):
        t = list(tokens)
        for _ in range(rnd.randint(1, n)):
            idx = [i for i, x in enumerate(t) if x not in (SEQUENCE, FALLBACK, CLOSE) and not x.startswith("p")]
            i = rnd.choice(idx)
            op = rnd.random()
            if op < 0.5:
                t[i] = rnd.choice(CONDITIONS if t[i].endswith("?") else ACTIONS)
            elif op < 0.7 and len(idx) > 2:
                del t[i]
            elif op < 0.85:
                t.insert(i, rnd.choice(ACTIONS))
            else:  # wrap a leaf in a parallel with a sibling action
                t[i:i + 1] = [rnd.choice(("p1(", "p2(")), t[i], rnd.choice(ACTIONS), CLOSE]
        if not validate_tokens(t, ALL_SKILLS):
            return t
    return list(tokens)


def test_random_tree_generator_is_valid():
    rnd = random.Random(1)
    for _ in range(500):
        t = random_tree(rnd)
        assert validate_tokens(t, ALL_SKILLS) == [], t
        if not any(x.startswith("p") and x.endswith("(") for x in t):
            assert is_valid_tokens(t, ALL_SKILLS)


# -- the tests ------------------------------------------------------------

def test_leaf_tables_match():
    assert tuple(_fast.LEAF_NAMES) == LEAF_NAMES
    assert _fast.LEAF_BASE == 10


@pytest.mark.parametrize("profile", PROFILE_NAMES)
@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("tree", REFERENCE_TREES)
def test_reference_trees(tree, scenario, profile):
    tokens = tokenize_compact(tree)
    assert validate_tokens(tokens, ALL_SKILLS) == []
    for seed in range(25):
        assert_agree(tokens, scenario, profile, seed * 7919 + 3)


def test_published_reference_points():
    c, _ = worlds(1, "deterministic")
    ev = Evaluator(c)
    import numpy as np

    r = ev(tokenize_compact(T1), np.random.default_rng(0))
    assert r.completed and abs(r.fitness - (-15.0)) < 0.1
    r = ev(tokenize_compact(T1_UNGUARDED), np.random.default_rng(0))
    assert r.completed and abs(r.fitness - (-98.0)) < 2.0
    assert ev(tokenize_compact(NEVER_MOVES), np.random.default_rng(0)).fitness < -700
    c2, _ = worlds(2, "deterministic")
    assert c2.run_seeded(tokenize_compact(T2), 1).completed
    c3, _ = worlds(3, "deterministic")
    assert c3.run_seeded(tokenize_compact(T3), 1).completed


@pytest.mark.parametrize("profile", PROFILE_NAMES)
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_single_leaf_tree(scenario, profile):
    for name in LEAF_NAMES:
        for seed in (0, 1, 2**63 - 1, 123456789):
            assert_agree([name], scenario, profile, seed)


@pytest.mark.parametrize("profile", PROFILE_NAMES)
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_random_trees(scenario, profile):
    rnd = random.Random(f"random-{scenario}-{profile}")
    for k in range(300):
        tokens = random_tree(rnd)
        assert_agree(tokens, scenario, profile, rnd.getrandbits(63))


@pytest.mark.parametrize("profile", PROFILE_NAMES)
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_mutated_reference_trees(scenario, profile):
    """Near-solutions exercise carrying, dropping, placing and the spawn-record quirk."""
    rnd = random.Random(f"mutants-{scenario}-{profile}")
    bases = [tokenize_compact(t) for t in (T1, T2, T3, PARALLEL_TREE)]
    held = placed = failed = 0
    for k in range(150):
        tokens = mutate(rnd, list(rnd.choice(bases)))
        res = assert_agree(tokens, scenario, profile, rnd.getrandbits(63))
        for run in res.runs:
            held += run.terms["holding"] > 0
            placed += run.terms["cubes_placed"] > 0
            failed += run.terms["failure_pb"] > 0
    # the corpus must actually reach the interesting transitions
    assert held > 0 and placed > 0
    if profile != "deterministic":
        assert failed > 0


def test_cube_record_quirk_is_exercised():
    """Carry, then move the arm (the cube drops onto the moved spawn record), then pick it again."""
    tree = tokenize_compact(
        "s( localise up tuck move_pick0 down pick up move_place down tuck move_pick0 up pick move_place down place )")
    for profile in PROFILE_NAMES:
        for seed in range(40):
            assert_agree(tree, 1, profile, seed)
            assert_agree(tree, 3, profile, seed)


def test_large_trees_use_the_heap_path():
    rnd = random.Random(7)
    for _ in range(6):
        # wide: a Parallel over hundreds of random subtrees, far beyond the on-stack node budget
        tokens = ["p1("]
        for _ in range(rnd.randint(150, 300)):
            tokens += random_tree(rnd, max_depth=2)
        tokens += ["up", CLOSE]
        assert validate_tokens(tokens, ALL_SKILLS) == []
        assert len([t for t in tokens if t != CLOSE]) > 600
        for scenario in SCENARIOS:
            assert_agree(tokens, scenario, "stochastic-3", rnd.getrandbits(63))


def test_deep_trees():
    # as deep as the Python reference can go with a raised recursion limit
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 20000))
    try:
        for depth in (50, 300, 1200):
            tokens = []
            for d in range(depth):
                tokens += [SEQUENCE if d % 2 == 0 else FALLBACK, "localise" if d % 3 else "have_block?"]
            tokens += ["up", "move_pick0"] + [CLOSE] * depth
            assert validate_tokens(tokens, ALL_SKILLS) == []
            for profile in ("deterministic", "stochastic-2"):
                assert_agree(tokens, 1, profile, depth)
    finally:
        sys.setrecursionlimit(old)
    # very deep: the C engine does not recurse, so no stack issue at all
    depth = 30000
    tokens = []
    for d in range(depth):
        tokens += [SEQUENCE if d % 2 == 0 else FALLBACK]
    tokens += ["localise"] + [CLOSE] * depth
    raw = _fast.run(encode(tokens), 2, PROFILES["stochastic-3"].as_tuple(), 5)
    assert len(raw) == 3 and all(1 <= r[8] <= 60 for r in raw)


def _codes(*vals: int) -> bytes:
    return array("h", vals).tobytes()


MALFORMED = {
    "empty": b"",
    "odd length": b"\x01\x00\x0a",
    "unknown code 4": _codes(1, 4, 10, 0),
    "unknown code 9": _codes(1, 9, 0),
    "unknown code 46": _codes(1, 46, 0),
    "unknown negative": _codes(1, -1, 0),
    "unknown large": _codes(2, 30000, 0),
    "extra close": _codes(1, 20, 0, 0),
    "close only": _codes(0),
    "unclosed": _codes(1, 20, 2, 21),
    "open only": _codes(2),
    "empty control": _codes(1, 0),
    "empty nested control": _codes(1, 2, 0, 20, 0),
    "two roots": _codes(1, 20, 0, 1, 20, 0),
    "leaf then leaf": _codes(20, 21),
    "leaf then close": _codes(20, 0),
    "parallel without threshold": _codes(3),
    "negative threshold": _codes(3, -2, 20, 0),
}


@pytest.mark.parametrize("name", MALFORMED)
def test_malformed_codes_raise(name):
    with pytest.raises(ValueError, match="malformed tree codes"):
        _fast.run(MALFORMED[name], 1, (0.0,) * 5, 1)


def test_bad_arguments():
    good = encode(tokenize_compact(T1))
    with pytest.raises(ValueError):
        _fast.run(good, 4, (0.0,) * 5, 1)
    with pytest.raises(ValueError):
        _fast.run(good, 1, (0.0,) * 4, 1)
    with pytest.raises(TypeError):
        _fast.run(good, 1, (0.0,) * 5, 1.5)
    with pytest.raises(TypeError):
        _fast.run(good, 1, (0.0,) * 5)
    with pytest.raises(TypeError):
        _fast.run("not bytes", 1, (0.0,) * 5, 1)


def test_result_layout():
    raw = _fast.run(encode(tokenize_compact(T2)), 2, (0.0,) * 5, 99)
    assert isinstance(raw, list) and len(raw) == 3
    for r in raw:
        assert len(r) == 9
        assert all(type(v) is float for v in r[:7])
        assert r[7] in (0, 1) and type(r[8]) is int


def test_seed_is_masked_like_the_reference():
    tokens = tokenize_compact(T1)
    for seed in (2**64 + 5, -1, 2**70 + 3):
        assert_agree(tokens, 1, "stochastic-3", seed)


# -- hypothesis -------------------------------------------------------------

@st.composite
def trees(draw, depth: int = 0, parent: str | None = None):
    if depth == 0 and draw(st.integers(0, 30)) == 0:
        return [draw(st.sampled_from(LEAF_NAMES))]
    opts = [t for t in (SEQUENCE, FALLBACK) if t != parent] + ["p1(", "p2("]
    opener = draw(st.sampled_from(opts))
    n = draw(st.integers(2 if opener == "p2(" else 1, 4))
    out = [opener]
    prev = None
    for k in range(n):
        last = k == n - 1
        choice = draw(st.integers(0, 9))
        if choice < 3 and depth < 4:
            out += draw(trees(depth + 1, opener))
            prev = None
        elif choice < 6 and not last:
            c = draw(st.sampled_from([c for c in CONDITIONS if c != prev]))
            out.append(c)
            prev = c
        else:
            out.append(draw(st.sampled_from(ACTIONS)))
            prev = None
    out.append(CLOSE)
    return out


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tokens=trees(), scenario=st.sampled_from(SCENARIOS), profile=st.sampled_from(PROFILE_NAMES),
       seed=st.integers(0, 2**63 - 1))
def test_hypothesis_agreement(tokens, scenario, profile, seed):
    assert validate_tokens(tokens, ALL_SKILLS) == []
    assert_agree(tokens, scenario, profile, seed)


@settings(max_examples=200, deadline=None)
@given(probs=st.tuples(*[st.sampled_from((0.0, 0.05, 0.3, 0.5, 1.0))] * 5), seed=st.integers(0, 2**63 - 1),
       tree=st.sampled_from(REFERENCE_TREES), scenario=st.sampled_from(SCENARIOS))
def test_hypothesis_custom_profiles(probs, seed, tree, scenario):
    profile = dict(zip(("p_loc", "p_pick", "p_place", "p_drop", "p_lost"), probs))
    c = OfficeWorld(scenario, profile, skills="all", engine="c")
    py = OfficeWorld(scenario, profile, skills="all", engine="python")
    tokens = tokenize_compact(tree)
    a, b = c.run_seeded(tokens, seed), py.run_seeded(tokens, seed)
    assert [(r.terms, r.completed, r.ticks) for r in a.runs] == [(r.terms, r.completed, r.ticks) for r in b.runs]


# -- the compiled encoder ---------------------------------------------------

def _python_encode(tokens) -> bytes:
    from llmgpbt.world.office import _codes

    saved = _codes._fast_encode
    _codes._fast_encode = None
    try:
        return _codes.encode(tokens)
    finally:
        _codes._fast_encode = saved


def test_compiled_encode_matches_the_python_encoder():
    from llmgpbt.world.office._codes import CODES

    rnd = random.Random(3)
    for _ in range(300):
        t = random_tree(rnd)
        assert encode(t) == _python_encode(t) == encode(tuple(t))
        if not any(x.startswith("p") for x in t):
            assert _fast.encode(t, CODES) == _python_encode(t)
    assert encode(["p2(", "up", "down", ")"]) == _codes(3, 2, 21, 22, 0)
    with pytest.raises(KeyError):
        _fast.encode(["p2(", "up", ")"], CODES)
    with pytest.raises(KeyError, match="nonsense"):
        encode(["s(", "nonsense", ")"])
    with pytest.raises(TypeError):
        _fast.encode(["s(", "up", ")"], [])
    assert encode([]) == b""
