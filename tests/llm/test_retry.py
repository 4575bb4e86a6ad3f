"""Retry-After parsing, the retry policy and key redaction (property-based where it reads text)."""

from __future__ import annotations

import email.utils
import math
import random

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from llmgpbt import ConfigError
from llmgpbt.llm import redact
from llmgpbt.llm import RetryPolicy, parse_retry_after

KEY_ALPHABET = st.characters(whitelist_categories=(), whitelist_characters=(
    "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_"))


@given(st.text(max_size=200))
@settings(max_examples=500)
def test_retry_after_never_raises_and_is_finite(text):
    value = parse_retry_after(text, now=1_700_000_000.0)
    assert value is None or (math.isfinite(value) and value >= 0)


@given(st.integers(min_value=0, max_value=10**9))
def test_retry_after_seconds(n):
    assert parse_retry_after(str(n)) == n
    assert parse_retry_after(f"  {n} ") == n


@given(st.integers(min_value=-10**6, max_value=10**8))
def test_retry_after_http_date(offset):
    now = 1_700_000_000.0
    text = email.utils.formatdate(now + offset, usegmt=True)
    assert parse_retry_after(text, now=now) == pytest.approx(max(0, offset), abs=1.0)


@pytest.mark.parametrize("value", [None, "", "soon", "nan", "inf", "-inf", "Mon, 99 Foo 2024 25:61:00 GMT"])
def test_unreadable_retry_after_is_none(value):
    assert parse_retry_after(value) is None


def test_policy_caps_the_server_and_jitters_its_own_backoff():
    p = RetryPolicy(attempts=3, base=1.0, cap=5.0, rng=random.Random(0))
    assert p.delay(0, retry_after=3600) == 5.0 and p.delay(0, retry_after=2.5) == 2.5
    assert all(0 <= p.delay(k) <= min(5.0, 2**k) for k in range(6))
    for bad in ({"attempts": 0}, {"base": math.nan}, {"cap": math.inf}, {"cap": -1}):
        with pytest.raises(ConfigError):
            RetryPolicy(**bad)


@given(st.text(KEY_ALPHABET, min_size=8, max_size=40), st.lists(st.text(max_size=30), max_size=6))
@settings(max_examples=500)
def test_redact_removes_every_occurrence(key, parts):
    assume(key not in "[REDACTED]")
    text = key.join(parts) + key
    out = redact(text, [key])
    assert key not in out
    assert out.count("[REDACTED]") >= text.count(key)
    assert redact(out, [key]) == out
    assert redact(text, []) == text and redact(text, [""]) == text
