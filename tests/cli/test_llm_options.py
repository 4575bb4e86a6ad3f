"""The LLM options of ``generate`` and ``plan`` (cli/_generate.py): ``--provider auto``, the prompt of a replay.

The loopback fake server is the one of tests/llm/conftest.py (loaded via tests/cli/conftest.py).
"""

from __future__ import annotations

import json
import socket

import llmgpbt.llm._auto as auto
from llmgpbt.cli import main

TREE = "['f(', 'cube0_placed?', 's(', 'localise', 'tuck', 'up', 'move_pick0', 'down', 'pick', ')', ')']"
TASK = "Take the cube to the place table and place it there."


def _port(fake) -> int:
    return fake.server.server_address[1]


def test_cli_auto_uses_the_local_server_and_says_so(fake_openai, monkeypatch, capsys):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    monkeypatch.setattr(auto, "LOOPBACK_SERVERS", ((_port(fake_openai), "Fake"),))
    fake_openai.script = [("ok", [TREE])]
    code = main(["generate", "Take the cube to the place table.", "--image", "none", "--no-cache", "-n", "1",
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert f"LLM provider openai at {fake_openai.base_url}, model fake-model" in err
    assert "choose another with --provider local|openai|replay" in err
    assert fake_openai.requests[-1][2]["model"] == "fake-model"
    assert json.loads(out)["stats"]["provider"] == "openai"


def test_cli_auto_follows_explicit_options(capsys, responses_dir):
    code = main(["generate", "Take the cube to the place table and place it there.", "--image", "none",
                 "--responses", str(responses_dir / "office-s1-minimal.json"), "-n", "2", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "LLM provider replay (--responses given)" in err


def test_replay_uses_the_recorded_prompt_variant_without_a_false_warning(capsys, caplog, responses_dir):
    caplog.set_level("WARNING", logger="llmgpbt.llm")
    code = main(["generate", TASK, "--image", "none", "--responses", str(responses_dir / "office-s1-detailed.json"),
                 "-n", "2", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "the detailed prompt, as in the recording" in err and json.loads(out)["stats"]["prompt"] == "detailed"
    assert "differs" not in err and not caplog.records


def test_replay_with_another_prompt_variant_warns(capsys, caplog, responses_dir):
    # (on the command line the warning reaches stderr through logging's last-resort handler)
    with caplog.at_level("WARNING", logger="llmgpbt.llm"):
        code = main(["generate", TASK, "--image", "none", "--prompt", "minimal", "-n", "2", "--json",
                     "--responses", str(responses_dir / "office-s1-detailed.json")])
    assert code == 0
    assert "the prompt variant (recorded: detailed, requested: minimal)" in caplog.text


def test_nothing_found_means_the_embedded_model(capsys, monkeypatch):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    closed = s.getsockname()[1]
    s.close()
    monkeypatch.setattr(auto, "LOOPBACK_SERVERS", ((closed, "nothing"),))
    from llmgpbt.cli._generate import provider_name
    from llmgpbt.cli._main import build_parser

    args = build_parser().parse_args(["generate", TASK])
    assert provider_name(args) == "local"
    assert "LLM provider local (no $OPENAI_API_KEY and no local server" in capsys.readouterr().err
