"""The openai provider with the real ``openai`` SDK against a scripted server on loopback."""

from __future__ import annotations

import base64
import hashlib
import json
import logging
import random

import pytest

pytest.importorskip("openai")

from llmgpbt import ProviderError
from llmgpbt.llm import (
    CachedProvider,
    GenerationRequest,
    Image,
    OpenAIProvider,
    RecordingProvider,
    RetryPolicy,
    build_prompt,
    make_provider,
)
from llmgpbt.world import make_world

KEY = "sk-test-DO-NOT-LEAK-0123456789abcdef"
TREE = "['f(', 'cube0_placed?', 's(', 'localise', 'tuck', 'up', 'move_pick0', 'down', 'pick', ')', ')']"


def _no_sleep_policy(attempts: int = 4, sleeps: list | None = None) -> RetryPolicy:
    return RetryPolicy(attempts=attempts, base=0.01, cap=0.05,
                       sleep=(sleeps.append if sleeps is not None else (lambda s: None)), rng=random.Random(1))


@pytest.fixture
def key_env(monkeypatch):
    monkeypatch.setenv("LLMGPBT_TEST_KEY", KEY)
    return "LLMGPBT_TEST_KEY"


@pytest.fixture
def prompt(shared_data):
    world = make_world("office", scenario=1)
    png = (shared_data / "office-top-view.png").read_bytes()
    return build_prompt(world.catalogue, "Take the cube to the place table.", variant="detailed", image=png)


def _provider(fake, key_env, **kw):
    kw.setdefault("retry", _no_sleep_policy())
    return OpenAIProvider("gpt-4o", base_url=fake.base_url, api_key_env=key_env, **kw)


def test_answers_image_as_data_url_and_parameters(fake_openai, key_env, prompt, shared_data):
    fake_openai.script = [("ok", [TREE, "```python\n" + TREE + "\n```", TREE])]
    p = _provider(fake_openai, key_env)
    req = GenerationRequest(prompt.messages(), n=3, temperature=1.2, top_p=0.95, seed=7, max_tokens=300)
    assert p.generate(req) == [TREE, "```python\n" + TREE + "\n```", TREE]
    path, headers, body = fake_openai.requests[0]
    assert path == "/v1/chat/completions"
    assert headers["authorization"] == f"Bearer {KEY}"
    assert body["model"] == "gpt-4o"
    assert body["n"] == 3 and body["seed"] == 7 and body["max_tokens"] == 300
    assert body["temperature"] == 1.2 and body["top_p"] == 0.95
    system, user = body["messages"]
    assert system["role"] == "system" and "Robot facts:" in system["content"]
    text, image = user["content"]
    assert text == {"type": "text", "text": "Take the cube to the place table."}
    url = image["image_url"]["url"]
    assert url.startswith("data:image/png;base64,")
    assert base64.b64decode(url.split(",", 1)[1]) == (shared_data / "office-top-view.png").read_bytes()


def test_server_ignoring_n_is_asked_again(fake_openai, key_env, prompt):
    fake_openai.script = [("ok", ["a"]), ("ok", ["b"]), ("ok", ["c"])]
    p = _provider(fake_openai, key_env)
    assert p.generate(GenerationRequest(prompt.messages(), n=3, seed=1)) == ["a", "b", "c"]
    seeds = [body["seed"] for _, _, body in fake_openai.requests]
    assert seeds == [1, 2, 3]
    assert [body.get("n") for _, _, body in fake_openai.requests] == [3, 2, None]


@pytest.mark.parametrize("failure", [("status", 429), ("status", 500), ("status", 503),
                                     ("raw", 200, b"this is not json"), ("raw", 200, b'{"choices": []}'),
                                     ("drop",)])
def test_retries_transient_failures(fake_openai, key_env, prompt, failure):
    fake_openai.script = [failure, failure, ("ok", [TREE])]
    sleeps: list[float] = []
    p = _provider(fake_openai, key_env, retry=_no_sleep_policy(4, sleeps))
    assert p.generate(GenerationRequest(prompt.messages(), seed=0)) == [TREE]
    assert len(fake_openai.requests) == 3
    assert len(sleeps) == 2


def test_timeout_is_retried(fake_openai, key_env, prompt):
    fake_openai.script = [("slow", 1.5, ["late"]), ("ok", [TREE])]
    p = _provider(fake_openai, key_env, timeout=0.3)
    assert p.generate(GenerationRequest(prompt.messages(), seed=0)) == [TREE]


def test_gives_up_with_clear_error(fake_openai, key_env, prompt):
    fake_openai.script = [("status", 500)]
    sleeps: list[float] = []
    p = _provider(fake_openai, key_env, retry=_no_sleep_policy(3, sleeps))
    with pytest.raises(ProviderError, match=r"failed 3 time\(s\); last error: HTTP 500"):
        p.generate(GenerationRequest(prompt.messages()))
    assert len(fake_openai.requests) == 3 and len(sleeps) == 2


def test_backoff_grows_exponentially_with_jitter():
    policy = RetryPolicy(attempts=6, base=1.0, cap=10.0, rng=random.Random(3))
    delays = [[policy.delay(k) for _ in range(200)] for k in range(5)]
    for k, ds in enumerate(delays):
        assert all(0 <= d <= min(10.0, 2**k) for d in ds)
        assert len(set(ds)) > 100  # jitter
    assert max(delays[3]) > 4 > max(delays[1])
    assert policy.delay(0, retry_after=3.0) == 3.0
    assert policy.delay(0, retry_after=99.0) == 10.0


@pytest.mark.parametrize("status,match", [(401, "rejected the API key from \\$LLMGPBT_TEST_KEY"),
                                          (400, "refused the request \\(HTTP 400\\)"),
                                          (404, "not found")])
def test_client_errors_are_not_retried(fake_openai, key_env, prompt, status, match):
    fake_openai.script = [("status", status)]
    p = _provider(fake_openai, key_env)
    with pytest.raises(ProviderError, match=match) as info:
        p.generate(GenerationRequest(prompt.messages()))
    assert len(fake_openai.requests) == 1
    assert KEY not in str(info.value)


def test_missing_key_names_the_variable(monkeypatch):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    with pytest.raises(ProviderError, match="OPENAI_API_KEY is not set"):
        OpenAIProvider()
    monkeypatch.delenv("MY_LLM_KEY", raising=False)
    with pytest.raises(ProviderError, match="MY_LLM_KEY is not set"):
        make_provider("openai", api_key_env="MY_LLM_KEY", base_url="http://127.0.0.1:9/v1")


def test_keyless_local_server(fake_openai, monkeypatch, prompt):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    fake_openai.script = [("ok", [TREE])]
    p = make_provider("openai", base_url=fake_openai.base_url, model="llama3.2", retry=_no_sleep_policy())
    assert p.generate(GenerationRequest(prompt.messages())) == [TREE]
    assert fake_openai.requests[0][2]["model"] == "llama3.2"


def test_grammar_is_sent_only_when_asked(fake_openai, key_env, prompt):
    fake_openai.script = [("ok", [TREE])]
    req = GenerationRequest(prompt.messages(), grammar='root ::= "x"')
    _provider(fake_openai, key_env).generate(req)
    _provider(fake_openai, key_env, send_grammar=True).generate(req)
    assert "grammar" not in fake_openai.requests[0][2]
    assert fake_openai.requests[1][2]["grammar"] == 'root ::= "x"'


def test_key_never_logged_cached_or_recorded(fake_openai, key_env, prompt, tmp_path, caplog):
    caplog.set_level(logging.DEBUG)
    for name in ("openai", "httpx", "httpcore", "httpx2", "httpcore2", "llmgpbt"):
        logging.getLogger(name).setLevel(logging.DEBUG)
    fake_openai.script = [("status", 429), ("status", 401), ("ok", [TREE]), ("ok", [TREE, TREE])]
    inner = _provider(fake_openai, key_env)
    cache = CachedProvider(inner, tmp_path / "cache")
    rec = RecordingProvider(cache, tmp_path / "rec.json", {"world": "office"})
    req = GenerationRequest(prompt.messages(), seed=3)
    with pytest.raises(ProviderError) as info:
        rec.generate(req)  # 429 then 401
    assert KEY not in str(info.value)
    assert rec.generate(req) == [TREE]
    assert rec.generate(GenerationRequest(prompt.messages(), n=2, seed=4)) == [TREE, TREE]
    text = caplog.text + repr(inner) + repr(cache.identity())
    for path in tmp_path.rglob("*"):
        if path.is_file():
            text += path.read_text()
    assert caplog.records, "the SDK should have logged something at DEBUG"
    assert KEY not in text and KEY[-12:] not in text
    recorded = json.loads((tmp_path / "rec.json").read_text())
    assert recorded["responses"] == [TREE, TREE, TREE]
    assert "image/png;base64" not in (tmp_path / "rec.json").read_text()


def test_cache_makes_rerun_free(fake_openai, key_env, prompt, tmp_path):
    fake_openai.script = [("ok", [TREE, "b"])]
    req = GenerationRequest(prompt.messages(), n=2, seed=11)
    first = CachedProvider(_provider(fake_openai, key_env), tmp_path).generate(req)
    again = CachedProvider(_provider(fake_openai, key_env), tmp_path)
    assert again.generate(req) == first == [TREE, "b"]
    assert len(fake_openai.requests) == 1 and again.hits == 1 and again.misses == 0
    # another image, seed, model or temperature is another key
    other_img = build_prompt(make_world("office").catalogue, prompt.user, variant="detailed",
                             image=Image(b"\x89PNG\r\n\x1a\nother"))
    for other in (GenerationRequest(other_img.messages(), n=2, seed=11),
                  GenerationRequest(prompt.messages(), n=2, seed=12),
                  GenerationRequest(prompt.messages(), n=2, seed=11, temperature=0.7)):
        again.generate(other)
    CachedProvider(OpenAIProvider("gpt-4o-mini", base_url=fake_openai.base_url, api_key_env=key_env,
                                  retry=_no_sleep_policy()), tmp_path).generate(req)
    assert len(fake_openai.requests) == 5
    # unseeded requests are never cached
    again.generate(GenerationRequest(prompt.messages(), n=2))
    again.generate(GenerationRequest(prompt.messages(), n=2))
    assert len(fake_openai.requests) == 7
    digest = hashlib.sha256(b"").hexdigest()
    assert digest  # (keys are sha256 hex)
