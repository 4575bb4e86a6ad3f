"""Hostile LLM servers and options: the key never leaks, every request ends in time, answers are bounded.

Every server here is a fake on 127.0.0.1 (tests/llm/conftest.py); each test
asserts the typed error (library) or exit status 2 without a traceback
(CLI), within a few seconds.
"""

from __future__ import annotations

import email.utils
import importlib.util
import json
import logging
import random
import time
import tracemalloc
from pathlib import Path

import pytest

pytest.importorskip("openai")

from llmgpbt import ConfigError, ProviderError
from llmgpbt.cli import main
from llmgpbt.llm import (
    MAX_ANSWER_CHARS,
    CachedProvider,
    GenerationRequest,
    OpenAIProvider,
    RecordingProvider,
    RetryPolicy,
    build_prompt,
    collect_trees,
)
from llmgpbt.llm.testing import ScriptedProvider
from llmgpbt.world import make_world

_spec = importlib.util.spec_from_file_location("_llm_fixtures", Path(__file__).parents[1] / "llm" / "conftest.py")
_llm = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_llm)
fake_openai = _llm.fake_openai

KEY = "sk-robust-SECRET-0123456789abcdefXYZ"
TREE = "['f(', 'cube0_placed?', 's(', 'localise', 'tuck', 'up', 'move_pick0', 'down', 'pick', ')', ')']"
MSGS = build_prompt(make_world("office").catalogue, "Take the cube to the place table.").messages()


@pytest.fixture
def key_env(monkeypatch):
    monkeypatch.setenv("LLMGPBT_ROBUST_KEY", KEY)
    return "LLMGPBT_ROBUST_KEY"


def _provider(fake, key_env, *, attempts=1, timeout=5.0, sleeps=None):
    retry = RetryPolicy(attempts=attempts, base=0.01, cap=5.0, rng=random.Random(0),
                        sleep=sleeps.append if sleeps is not None else (lambda s: None))
    return OpenAIProvider("gpt-4o", base_url=fake.base_url, api_key_env=key_env, timeout=timeout, retry=retry)


def _cli(capsys, *argv):
    code = main(["generate", "Take the cube to the place table.", "--image", "none", *argv])
    out, err = capsys.readouterr()
    return code, out, err


# ------------------------------------------------------------------ the key


def test_key_echoed_in_an_error_body_is_redacted(fake_openai, key_env, caplog):
    fake_openai.script = [("echo", 500), ("echo", 400)]
    p = _provider(fake_openai, key_env, attempts=2)
    caplog.set_level(logging.DEBUG)
    with pytest.raises(ProviderError) as info:
        p.generate(GenerationRequest(MSGS, seed=1))
    assert fake_openai.requests[0][1]["authorization"] == f"Bearer {KEY}"  # the server did see it
    assert "HTTP 400" in str(info.value) and "[REDACTED]" in str(info.value)
    assert KEY not in str(info.value) and KEY[:12] not in str(info.value)
    assert all(KEY not in r.getMessage() for r in caplog.records)


def test_key_echoed_in_an_answer_is_redacted_in_cache_and_record(fake_openai, key_env, tmp_path):
    fake_openai.script = [("ok", [f"{TREE} (your key is {KEY})"])]
    p = RecordingProvider(CachedProvider(_provider(fake_openai, key_env), tmp_path / "cache"), tmp_path / "rec.json")
    (answer,) = p.generate(GenerationRequest(MSGS, seed=2))
    assert KEY not in answer and "[REDACTED]" in answer
    files = [tmp_path / "rec.json", *(tmp_path / "cache").rglob("*.json")]
    assert len(files) == 2 and all(KEY not in f.read_text() for f in files)


def test_cli_never_prints_the_key(fake_openai, key_env, capsys, tmp_path):
    fake_openai.script = [("echo", 400)]
    code, out, err = _cli(capsys, "--provider", "openai", "--base-url", fake_openai.base_url,
                          "--api-key-env", key_env, "--no-cache", "--retries", "1", "-n", "1")
    assert code == 2 and "Traceback" not in err
    assert "HTTP 400" in err and KEY not in out + err


# ------------------------------------------------------------------ time


@pytest.mark.parametrize("where", ["body", "headers"])
def test_a_trickling_server_cannot_outlive_the_timeout(fake_openai, key_env, where):
    fake_openai.script = [("trickle", where, 0.2)]
    p = _provider(fake_openai, key_env, attempts=2, timeout=1.0)
    t0 = time.monotonic()
    with pytest.raises(ProviderError, match="failed 2 time"):
        p.generate(GenerationRequest(MSGS, seed=3))
    assert time.monotonic() - t0 < 4.0  # two attempts of 1 s each, not the ~20 s the trickle lasts


@pytest.mark.parametrize("value", ["inf", "nan", "0", "-3", "1e999"])
def test_timeout_must_be_finite_and_positive(capsys, value):
    code, out, err = _cli(capsys, "--provider", "openai", "--base-url", "http://127.0.0.1:9/v1", "--timeout", value)
    assert code == 2 and "--timeout" in err and "Traceback" not in err
    with pytest.raises(ConfigError, match="finite number of seconds"):
        OpenAIProvider(base_url="http://127.0.0.1:9/v1", timeout=float(value))


def test_retry_after_http_date_is_honoured_and_capped(fake_openai, key_env):
    soon = email.utils.formatdate(time.time() + 3, usegmt=True)
    late = email.utils.formatdate(time.time() + 3600, usegmt=True)
    fake_openai.script = [("headers", 429, {"retry-after": soon}), ("headers", 503, {"retry-after": late}),
                          ("ok", [TREE])]
    sleeps: list[float] = []
    p = _provider(fake_openai, key_env, attempts=3, sleeps=sleeps)
    assert p.generate(GenerationRequest(MSGS, seed=4)) == [TREE]
    assert 1.0 <= sleeps[0] <= 3.0  # the date's distance (to the second), not the jittered backoff (<= 0.01 s)
    assert sleeps[1] == 5.0  # an hour away: capped


# ------------------------------------------------------------------ size


def test_a_20_mb_answer_is_refused_with_bounded_memory(fake_openai, key_env, tmp_path):
    fake_openai.script = [("big", 20_000_000)]
    p = CachedProvider(_provider(fake_openai, key_env), tmp_path / "cache")
    tracemalloc.start()
    try:
        t0 = time.monotonic()
        with pytest.raises(ProviderError, match="larger than"):
            p.generate(GenerationRequest(MSGS, seed=5))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 30_000_000 and time.monotonic() - t0 < 8.0
    assert not list((tmp_path / "cache").rglob("*.json"))  # nothing cached


def test_oversized_answers_are_cut_before_caching_and_recording(tmp_path):
    huge = "x" * (3 * MAX_ANSWER_CHARS)
    inner = ScriptedProvider([huge])
    p = RecordingProvider(CachedProvider(inner, tmp_path / "cache"), tmp_path / "rec.json")
    p.generate(GenerationRequest(MSGS, seed=6))
    (entry,) = (tmp_path / "cache").rglob("*.json")
    assert len(json.loads(entry.read_text())["answers"][0]) == MAX_ANSWER_CHARS + 1
    assert len(json.loads((tmp_path / "rec.json").read_text())["responses"][0]) == MAX_ANSWER_CHARS + 1
    assert (tmp_path / "rec.json").stat().st_size < 2 * MAX_ANSWER_CHARS


# ------------------------------------------------------------------ options


@pytest.mark.parametrize("value", ["0", "-3", "x"])
def test_batch_size_must_be_positive(capsys, value, tmp_path):
    code, out, err = _cli(capsys, "--provider", "replay", "--responses", str(tmp_path / "none.json"),
                          "--batch-size", value)
    assert code == 2 and "--batch-size" in err and "Traceback" not in err
    prompt = build_prompt(make_world("office").catalogue, "Take the cube.")
    with pytest.raises(ConfigError, match="batch size"):
        collect_trees(ScriptedProvider([TREE]), prompt, make_world("office").catalogue,
                      lambda t: (0.0, False), 1, batch_size=int(value) if value != "x" else 0)


@pytest.mark.parametrize("value", ["0", "-1", "inf", "nan"])
def test_llm_seconds_must_be_finite_and_positive(capsys, value):
    code, out, err = _cli(capsys, "--llm-seconds", value)
    assert code == 2 and "--llm-seconds" in err and "Traceback" not in err


def test_the_llm_time_limit_cuts_a_slow_request_and_its_retries(fake_openai, key_env):
    from llmgpbt.llm import DeadlineExceeded

    fake_openai.script = [("slow", 5.0, [TREE])]
    p = _provider(fake_openai, key_env, attempts=3, timeout=30.0)
    t0 = time.monotonic()
    with pytest.raises(DeadlineExceeded):
        p.generate(GenerationRequest(MSGS, seed=7, deadline=time.monotonic() + 0.5))
    assert time.monotonic() - t0 < 2.0
    fake_openai.script = [("status", 503)]
    slow_retry = OpenAIProvider("gpt-4o", base_url=fake_openai.base_url, api_key_env=key_env,
                                retry=RetryPolicy(attempts=3, base=10.0, cap=10.0, rng=random.Random(3)))
    t0 = time.monotonic()
    with pytest.raises(DeadlineExceeded, match="before a retry"):
        slow_retry.generate(GenerationRequest(MSGS, seed=8, deadline=time.monotonic() + 1.0))
    assert time.monotonic() - t0 < 2.0
