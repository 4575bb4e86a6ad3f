"""The compact fitness journal: exact round trip, damaged bytes give a ConfigError, never another error."""

import math

import pytest
from hypothesis import given, settings, strategies as st

from llmgpbt import ConfigError
from llmgpbt.gp._journal import decode_chunk, encode_chunk, frame, read_frames

tokens = st.sampled_from(["s(", "f(", ")", "a", "b", "x?", "move_pick0", "p2("]) | st.text(min_size=1, max_size=6)
trees = st.lists(tokens, min_size=1, max_size=30).map(tuple)
values = st.none() | st.floats(allow_nan=False)
entries = st.dictionaries(trees, values, max_size=60)


@given(entries)
@settings(max_examples=200, deadline=None)
def test_round_trip_is_exact(journal):
    back = dict(decode_chunk(encode_chunk(journal.items())))
    assert back.keys() == journal.keys()
    for tree, value in journal.items():
        got = back[tree]
        assert got is None if value is None else (got == value and math.copysign(1, got) == math.copysign(1, value))


def test_more_than_255_tokens_and_long_trees():
    journal = {tuple(f"t{i}" for i in range(k, k + 300)): float(k) for k in range(5)}
    journal[("a",) * 1000] = None
    assert dict(decode_chunk(encode_chunk(journal.items()))) == journal


def test_compact():
    journal = [(("s(", "a", f"b{i % 7}", "f(", "x?", "c", ")", ")"), None) for i in range(5000)]
    journal += [(("f(",) + ("a",) * (i % 50) + (")",), None) for i in range(5000)]
    assert len(encode_chunk(journal)) < 2 * 10_000


@given(st.binary(max_size=300))
@settings(max_examples=300, deadline=None)
def test_garbage_is_a_config_error(data):
    try:
        decode_chunk(data)
    except ConfigError:
        pass
    try:
        list(read_frames(data, "journal.bin"))
    except ConfigError:
        pass


@given(entries, st.data())
@settings(max_examples=100, deadline=None)
def test_flipped_or_truncated_chunk_is_a_config_error_or_decodes(journal, data):
    chunk = bytearray(encode_chunk(journal.items()))
    i = data.draw(st.integers(0, len(chunk) - 1))
    chunk[i] ^= data.draw(st.integers(1, 255))
    try:
        decode_chunk(bytes(chunk))
    except ConfigError:
        pass
    with pytest.raises(ConfigError):
        list(read_frames(frame(bytes(chunk))[:-1], "journal.bin"))
