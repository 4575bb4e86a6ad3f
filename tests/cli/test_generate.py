"""``llmgpbt generate`` end to end (replay, and openai against the loopback server)."""

from __future__ import annotations

import json

import pytest

from llmgpbt.cli import main

TASK = "Take the cube to the place table and place it there."


def _run(capsys, *argv):
    code = main(["generate", TASK, *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_replay_json(capsys, responses_dir, shared_data):
    code, out, err = _run(capsys, "--provider", "replay", "--responses", str(responses_dir / "office-s1-detailed.json"),
                          "--prompt", "detailed", "--image", str(shared_data / "office-top-view.png"),
                          "-n", "5", "--threshold", "-30", "--seed", "1", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert len(data["trees"]) == 5
    for t in data["trees"]:
        assert t["fitness"] >= -30 and t["completed"] is True and t["tree"].startswith(("f(", "s("))
    st = data["stats"]
    assert st["provider"] == "replay" and st["acceptance"]["accepted"] == 5
    assert st["acceptance"]["threshold"] == -30 and st["episodes"] >= 1
    assert st["answers"] >= 5 and isinstance(st["problems"], dict)
    # same seed, same output
    code2, out2, _ = _run(capsys, "--provider", "replay", "--responses", str(responses_dir / "office-s1-detailed.json"),
                          "--prompt", "detailed", "--image", str(shared_data / "office-top-view.png"),
                          "-n", "5", "--threshold", "-30", "--seed", "1", "--json")
    assert json.loads(out2) == data


def test_replay_minimal_prompt_rarely_completes(capsys, responses_dir):
    code, out, err = _run(capsys, "--provider", "replay", "--responses", str(responses_dir / "office-s1-minimal.json"),
                          "--image", "none", "-n", "3", "--threshold", "-30", "--budget", "10", "--json")
    data = json.loads(out)
    assert data["stats"]["answers"] == 10
    assert "accepted" in err and code in (0, 1)


def test_default_image_falls_back_with_a_note(capsys, responses_dir, monkeypatch):
    import llmgpbt.export as export

    monkeypatch.delattr(export, "render_world_png", raising=False)
    code, out, err = _run(capsys, "--provider", "replay", "--responses", str(responses_dir / "office-s1-minimal.json"),
                          "-n", "1", "--json")
    assert "no world renderer" in err and json.loads(out)["stats"]["image"] == "none (no renderer)"


def test_default_image_uses_the_renderer(capsys, responses_dir, monkeypatch, tmp_path):
    import llmgpbt.export as export

    monkeypatch.setattr(export, "render_world_png", lambda world: b"\x89PNG\r\n\x1a\nfake", raising=False)
    code, out, err = _run(capsys, "--provider", "replay", "--responses", str(responses_dir / "office-s1-minimal.json"),
                          "-n", "1", "--json", "--record", str(tmp_path / "r.json"))
    assert json.loads(out)["stats"]["image"] == "rendered"
    assert json.loads((tmp_path / "r.json").read_text())["image_sha256"]


@pytest.mark.parametrize("argv,match", [
    (["--provider", "opnai"], "did you mean `openai`"),
    (["--provider", "replay"], "needs --responses"),
    (["--provider", "replay", "--responses", "x.json", "--base-url", "http://h"], "--base-url is an option of --provider openai"),
    (["--threshold", "good", "--image", "none"], "threshold 'good'"),
    (["--image", "/no/such.png"], "--image '/no/such.png'"),
    (["-n", "0"], "-n must be at least 1"),
])
def test_user_errors(capsys, argv, match):
    code, out, err = _run(capsys, *argv)
    assert code == 2 and match in err


def test_openai_missing_key(capsys, monkeypatch):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    code, out, err = _run(capsys, "--provider", "openai", "--image", "none", "--no-cache")
    assert code == 2 and "OPENAI_API_KEY is not set" in err


def test_print_prompt(capsys):
    code, out, err = _run(capsys, "--print-prompt", "--prompt", "detailed", "--scenario", "2")
    assert code == 0 and "Robot facts:" in out and "move_pick2" in out and TASK in out


def test_openai_cli_cache_and_record(capsys, fake_openai, monkeypatch, tmp_path, shared_data):
    key = "sk-cli-secret-value-123456"
    monkeypatch.setenv("MY_KEY", key)
    good = "['f(', 'cube0_placed?', 's(', 'localise', 'tuck', 'up', 'move_pick0', 'down', 'pick', ')', ')']"
    fake_openai.script = [("ok", ["Sure: " + good, good]), ("ok", [good])]
    argv = ["--provider", "openai", "--base-url", fake_openai.base_url, "--api-key-env", "MY_KEY",
            "--image", str(shared_data / "office-top-view.png"), "-n", "2", "--seed", "3",
            "--cache-dir", str(tmp_path / "cache"), "--record", str(tmp_path / "rec.json"), "--json"]
    code, out, err = _run(capsys, *argv)
    assert code == 0, err
    data = json.loads(out)
    assert data["stats"]["problems"] == {"extra_text": 1} and data["stats"]["requests"] == 2
    assert len(fake_openai.requests) == 2
    follow = fake_openai.requests[1][2]["messages"]
    assert follow[2] == {"role": "assistant", "content": "Sure: " + good}
    assert "extra_text" not in follow[3]["content"] and "answer with the tree only" in follow[3]["content"]
    # the rerun is served from the cache: no new call
    code, out2, err = _run(capsys, *argv)
    assert len(fake_openai.requests) == 2
    assert json.loads(out2)["trees"] == data["trees"] and json.loads(out2)["stats"]["cache"] == {"hits": 2, "misses": 0}
    text = (tmp_path / "rec.json").read_text() + out + out2 + err
    text += "".join(p.read_text() for p in (tmp_path / "cache").rglob("*.json"))
    assert key not in text
    rec = json.loads((tmp_path / "rec.json").read_text())
    assert rec["image"].endswith("office-top-view.png") and rec["world"] == "office"
    assert rec["responses"] == ["Sure: " + good, good]
