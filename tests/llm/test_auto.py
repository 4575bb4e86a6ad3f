"""``choose_provider`` (``--provider auto``): key -> openai, a loopback server -> that server, else the embedded model.

The command-line side is in tests/cli/test_llm_options.py.
"""

from __future__ import annotations

import socket
import time

import llmgpbt.llm._auto as auto
from llmgpbt.llm import Choice, choose_provider, probe_models


def _port(fake) -> int:
    return fake.server.server_address[1]


def _closed_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_a_key_in_the_environment_chooses_openai():
    def probe(port, timeout):
        raise AssertionError("no probe when a key is set")

    choice = choose_provider({"OPENAI_API_KEY": "sk-x"}, probe)
    assert choice == Choice("openai", "$OPENAI_API_KEY is set")
    assert "--provider local|openai|replay" in choice.describe()
    assert choose_provider({"MY_KEY": "k"}, probe, api_key_env="MY_KEY").name == "openai"


def test_a_loopback_server_chooses_it_and_its_first_model(fake_openai):
    port = _port(fake_openai)
    assert probe_models(port, 0.5) == ["fake-model", "other-model"]
    choice = choose_provider({"OPENAI_API_KEY": "  "}, servers=((_closed_port(), "A"), (port, "Fake")))
    assert (choice.name, choice.base_url, choice.model) == ("openai", f"http://127.0.0.1:{port}/v1", "fake-model")
    assert f"127.0.0.1:{port}" in choice.reason and "Fake" in choice.reason


def test_preference_order_and_servers_without_models(fake_openai):
    seen = []

    def probe(port, timeout):
        seen.append(port)
        return {8080: ["b"], 1234: ["c"], 11434: []}.get(port)

    choice = choose_provider({}, probe)
    assert sorted(seen) == sorted(p for p, _ in auto.LOOPBACK_SERVERS)
    assert choice.model == "b" and choice.base_url == "http://127.0.0.1:8080/v1"  # Ollama has no model: skipped
    fake_openai.models = None  # 404
    assert probe_models(_port(fake_openai), 0.5) is None


def test_nothing_found_chooses_the_embedded_model_quickly():
    hung = socket.socket()  # accepts connections (backlog) but never answers
    hung.bind(("127.0.0.1", 0))
    hung.listen(8)
    try:
        t0 = time.monotonic()
        choice = choose_provider({}, servers=((hung.getsockname()[1], "hung"), (_closed_port(), "closed")))
        assert time.monotonic() - t0 < 1.0
    finally:
        hung.close()
    assert choice.name == "local" and choice.base_url is None and "embedded model" in choice.reason


def test_only_loopback_is_probed(monkeypatch):
    hosts = []

    class Conn:
        def __init__(self, host, port, timeout):
            hosts.append(host)
            raise OSError("refused")

    monkeypatch.setattr(auto.http.client, "HTTPConnection", Conn)
    assert choose_provider({}).name == "local"
    assert hosts and set(hosts) == {"127.0.0.1"}
