"""Replay, recording, cache, registry and the local adapter (no network, no model)."""

from __future__ import annotations

import json

import pytest

from llmgpbt import ConfigError, ProviderError, UnknownNameError
from llmgpbt.llm import (
    DEFAULT_PROVIDER,
    CachedProvider,
    GenerationRequest,
    LocalProvider,
    RecordingProvider,
    ReplayProvider,
    build_prompt,
    load_recording,
    make_provider,
    provider_names,
    request_key,
)
from llmgpbt.llm.testing import ScriptedProvider
from llmgpbt.world import make_world

MSGS = build_prompt(make_world("office").catalogue, "Take the cube to the place table.").messages()


def test_registry_and_did_you_mean():
    assert {"openai", "local", "replay"} <= set(provider_names())
    assert DEFAULT_PROVIDER == "auto"
    with pytest.raises(UnknownNameError, match="did you mean `openai`"):
        make_provider("opnai")
    with pytest.raises(ConfigError, match="does not take base_url"):
        make_provider("local", base_url="http://x")
    with pytest.raises(ConfigError, match="needs a recorded answers file"):
        make_provider("replay")


def test_replay_recorded_file(responses_dir):
    rec = load_recording(responses_dir / "office-s1-detailed.json")
    assert len(rec.responses) == 50 and rec.meta["scenario"] == 1
    p = ReplayProvider(rec)
    a = p.generate(GenerationRequest(MSGS, n=10, seed=1))
    assert a == p.generate(GenerationRequest(MSGS, n=10, seed=1))  # same seed, same sample
    assert a != p.generate(GenerationRequest(MSGS, n=10, seed=2))
    assert set(a) <= set(rec.responses)
    # a sample without replacement: 50 draws are a permutation of the pool
    full = p.generate(GenerationRequest(MSGS, n=50, seed=3))
    assert sorted(full) == sorted(rec.responses)
    assert len(p.generate(GenerationRequest(MSGS, n=120, seed=3))) == 120
    unseeded = {tuple(p.generate(GenerationRequest(MSGS, n=5))) for _ in range(5)}
    assert len(unseeded) > 1


def test_replay_strict_prompt_check(responses_dir):
    p = ReplayProvider(responses_dir / "office-s1-minimal.json", strict=True)
    with pytest.raises(ProviderError, match="differs from the recording in the task"):
        p.generate(GenerationRequest(MSGS))
    rec = p.recording
    ok = [{"role": "system", "content": rec.system}, {"role": "user", "content": rec.user}]
    assert p.generate(GenerationRequest(ok, n=2, seed=0))


@pytest.mark.parametrize("content,match", [
    ("not json", "cannot read"), ('{"responses": []}', "non-empty list"), ("[1]", "JSON object"),
    ('{"responses": ["a"], "followups": [1]}', "followups"),
])
def test_bad_recordings(tmp_path, content, match):
    f = tmp_path / "r.json"
    f.write_text(content)
    with pytest.raises(ProviderError, match=match):
        load_recording(f)
    with pytest.raises(ProviderError, match="not found"):
        load_recording(tmp_path / "missing.json")


def test_record_then_replay_roundtrip(tmp_path):
    inner = ScriptedProvider(["a1", "a2", "fix"])
    rec = RecordingProvider(inner, tmp_path / "run.json", {"world": "office", "scenario": 1, "prompt_variant": "minimal"})
    first = rec.generate(GenerationRequest(MSGS, n=2, seed=0))
    follow = list(MSGS) + [{"role": "assistant", "content": "a1"}, {"role": "user", "content": "rejected: ..."}]
    rec.generate(GenerationRequest(follow, seed=1))
    data = json.loads((tmp_path / "run.json").read_text())
    assert data["responses"] == first == ["a1", "a2"]
    assert data["world"] == "office" and data["system"] == MSGS[0]["content"] and data["user"] == MSGS[1]["content"]
    assert data["requested_sampling"] == {"temperature": 1.2, "top_p": 0.95}
    assert data["followups"][0]["responses"] == ["fix"]
    replay = ReplayProvider(tmp_path / "run.json", strict=True)
    assert sorted(replay.generate(GenerationRequest(MSGS, n=2, seed=5))) == ["a1", "a2"]
    assert replay.generate(GenerationRequest(follow, seed=9)) == ["fix"]  # the recorded follow-up


def test_cache_key_covers_the_request():
    base = GenerationRequest(MSGS, n=2, seed=1)
    ident = {"provider": "x", "model": "m"}
    k = request_key(base, ident)
    assert k == request_key(GenerationRequest(MSGS, n=2, seed=1), ident)
    variants = [GenerationRequest(MSGS, n=3, seed=1), GenerationRequest(MSGS, n=2, seed=2),
                GenerationRequest(MSGS, n=2, seed=1, top_p=0.5), GenerationRequest(MSGS, n=2, seed=1, max_tokens=5),
                GenerationRequest(MSGS, n=2, seed=1, grammar="g"),
                GenerationRequest(MSGS[:1] + [{"role": "user", "content": "other task"}], n=2, seed=1)]
    keys = {request_key(v, ident) for v in variants} | {request_key(base, {"provider": "x", "model": "m2"})}
    assert k not in keys and len(keys) == len(variants) + 1


def test_cache_hits_and_corrupt_entries(tmp_path):
    inner = ScriptedProvider(["a", "b", "c"])
    cache = CachedProvider(inner, tmp_path)
    req = GenerationRequest(MSGS, seed=4)
    assert cache.generate(req) == ["a"] and cache.generate(req) == ["a"]
    assert (cache.hits, cache.misses, len(inner.requests)) == (1, 1, 1)
    for f in tmp_path.rglob("*.json"):
        f.write_text("{broken")
    assert cache.generate(req) == ["b"]  # a corrupt entry is a miss, and is rewritten
    assert CachedProvider(inner, tmp_path).generate(req) == ["b"]


def test_request_validation():
    with pytest.raises(ConfigError):
        GenerationRequest(MSGS, n=0)
    with pytest.raises(ConfigError):
        GenerationRequest(MSGS, temperature=3)
    with pytest.raises(ConfigError):
        GenerationRequest([])
    with pytest.raises(ConfigError):
        GenerationRequest([{"text": "x"}])


def test_local_provider_answers_requests(monkeypatch):
    calls = []

    def complete(self, messages, *, n, temperature, top_p, seed, grammar, max_tokens, deadline):
        calls.append(("gen", messages, n, temperature, top_p, seed, grammar, max_tokens, deadline))
        return [f"answer {i}" for i in range(n)]

    monkeypatch.setattr(LocalProvider, "complete", complete)
    p = make_provider("local", model="/models/x.gguf")
    assert isinstance(p, LocalProvider) and p._server is None  # lazy: nothing loaded yet
    assert p.model_path == "/models/x.gguf" and p.sequential
    out = p.generate(GenerationRequest(MSGS, n=2, seed=3, grammar="root ::= x", max_tokens=64, temperature=0.8,
                                       deadline=12.5))
    assert out == ["answer 0", "answer 1"]
    _, messages, n, t, top_p, seed, grammar, max_tokens, deadline = calls[0]
    assert messages == list(MSGS) and (n, t, top_p, seed, grammar, max_tokens) == (2, 0.8, 0.95, 3, "root ::= x", 64)
    assert deadline == 12.5


def test_local_provider_checks_answer_count(monkeypatch):
    monkeypatch.setattr(LocalProvider, "complete", lambda self, messages, **kw: ["only one"])
    with pytest.raises(ProviderError, match="returned 1 answers, expected 3"):
        LocalProvider().generate(GenerationRequest(MSGS, n=3))


@pytest.mark.parametrize("scenario,variant", [(1, "detailed"), (1, "minimal"), (2, "detailed"), (2, "minimal")])
def test_replay_of_the_matching_prompt_does_not_warn(responses_dir, caplog, scenario, variant):
    rec = load_recording(responses_dir / f"office-s{scenario}-{variant}.json")
    world = make_world("office", scenario=scenario)
    # today's prompt: its facts and format example are worded differently from the recorded one
    msgs = build_prompt(world.catalogue, rec.user, variant=variant, robot=world.robot_description).messages()
    assert msgs[0]["content"] != rec.system
    with caplog.at_level("WARNING", logger="llmgpbt.llm"):
        ReplayProvider(rec, strict=True).generate(GenerationRequest(msgs, n=2, seed=0))
    assert not caplog.records


def test_replay_warns_when_the_prompt_truly_differs(responses_dir, caplog):
    rec = load_recording(responses_dir / "office-s1-detailed.json")
    world = make_world("office", scenario=1)
    minimal = build_prompt(world.catalogue, rec.user, variant="minimal").messages()
    with pytest.raises(ProviderError, match=r"prompt variant \(recorded: detailed, requested: minimal\)"):
        ReplayProvider(rec, strict=True).generate(GenerationRequest(minimal, seed=0))
    other = build_prompt(make_world("office", scenario=2).catalogue, rec.user, variant="detailed").messages()
    with pytest.raises(ProviderError, match=r"the skills \(not recorded: .*move_pick2"):
        ReplayProvider(rec, strict=True).generate(GenerationRequest(other, seed=0))
    p = ReplayProvider(rec)
    with caplog.at_level("WARNING", logger="llmgpbt.llm"):
        p.generate(GenerationRequest(minimal, seed=0))
        p.generate(GenerationRequest(minimal, seed=1))
    assert len(caplog.records) == 1 and "served anyway" in caplog.records[0].getMessage()
