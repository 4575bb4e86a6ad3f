"""``llmgpbt`` itself: the command list, exit statuses, one-line errors, the world options of every command."""

from __future__ import annotations

import errno

import pytest

import llmgpbt.cli._worlds as worlds_cmd
from llmgpbt import ConfigError
from llmgpbt.cli import main
from llmgpbt.cli._main import _COMMANDS

S1 = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"


def test_top_level_help_lists_every_command_on_one_line(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    listed = {line.split()[0] for line in out.splitlines() if line.startswith("    ") and line.split()}
    assert set(_COMMANDS) <= listed
    lines = out.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("    ") and line.split() and line.split()[0] in _COMMANDS:
            assert len(line.split()) > 1, f"{line!r}: the description is not on the command's line"
            following = lines[i + 1] if i + 1 < len(lines) else ""
            assert not following.strip() or following.split()[0] in _COMMANDS, f"{line!r} wraps onto {following!r}"


def test_no_command_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().err


def test_every_command_has_help(capsys):
    for name in _COMMANDS:
        assert main([name, "--help"]) == 0, name
        assert "usage: llmgpbt " + name in capsys.readouterr().out


def _failing(monkeypatch, exc):
    def run(args):
        raise exc
    monkeypatch.setattr(worlds_cmd, "run", run)


@pytest.mark.parametrize("exc,code,message", [
    (ConfigError("bad thing"), 2, "llmgpbt worlds: error: bad thing"),
    (KeyboardInterrupt(), 130, "llmgpbt worlds: interrupted"),
    (OSError(errno.ENOSPC, "No space left on device", "/data/run/records.jsonl"), 2,
     "llmgpbt worlds: error: No space left on device: '/data/run/records.jsonl'"),
    (PermissionError(errno.EACCES, "Permission denied", "/root/x"), 2,
     "llmgpbt worlds: error: Permission denied: '/root/x'"),
    (MemoryError(), 2, "llmgpbt worlds: error: out of memory"),
])
def test_errors_become_one_line_and_an_exit_status(monkeypatch, capsys, exc, code, message):
    monkeypatch.delenv("LLMGPBT_DEBUG", raising=False)
    _failing(monkeypatch, exc)
    assert main(["worlds"]) == code
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1 and "Traceback" not in err


def test_a_bug_asks_for_a_report_and_shows_the_traceback_only_when_asked(monkeypatch, capsys):
    _failing(monkeypatch, ZeroDivisionError("division by zero"))
    monkeypatch.delenv("LLMGPBT_DEBUG", raising=False)
    assert main(["worlds"]) == 70
    err = capsys.readouterr().err
    assert "internal error (ZeroDivisionError: division by zero)" in err and "please report" in err
    assert "Traceback" not in err and "LLMGPBT_DEBUG=1" in err
    monkeypatch.setenv("LLMGPBT_DEBUG", "1")
    assert main(["worlds"]) == 70
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError" in err


def test_worlds_points_at_commands_not_at_repository_files(capsys):
    assert main(["worlds"]) == 0
    out = capsys.readouterr().out
    assert "office" in out and "door" in out
    assert ".md" not in out and "llmgpbt skills" in out


def test_skills_defaults_to_the_office_world(capsys):
    assert main(["skills"]) == 0
    out = capsys.readouterr().out
    assert "move_pick0" in out and "task_done?" in out or "cube0_placed?" in out


@pytest.mark.parametrize("argv", [
    ["evaluate", "--json", S1],
    ["skills", "--format", "json"],
])
def test_short_o_is_the_world_option_everywhere(capsys, argv):
    assert main([*argv, "-o", "profile=nosuchprofile"]) == 2
    assert "nosuchprofile" in capsys.readouterr().err


def test_short_o_in_export_and_render_world(tmp_path, capsys):
    assert main(["export", S1, "-w", "office", "-o", "skills=noise7", "--out", str(tmp_path / "t.xml")]) == 0
    assert main(["render-world", "-o", "scenario=2", "--out", str(tmp_path / "w.png")]) == 0
    assert (tmp_path / "w.png").read_bytes()[:4] == b"\x89PNG"
    assert main(["render-world", "-o", "scenario=9", "--out", str(tmp_path / "w.png")]) == 2
    assert "scenario" in capsys.readouterr().err
