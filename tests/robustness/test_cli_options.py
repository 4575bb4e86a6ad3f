"""Every command refuses a bad number the same way: exit 2, one clear line naming the flag, no traceback, at once.

The rules live in ``llmgpbt.cli._common`` (docs/reliability.md, "Command-line
option rules"); this suite runs each command with out-of-range values so
that a command which forgets them (or parses a flag its own way) fails here.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import llmgpbt
from llmgpbt.cli import main

S1 = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"
TASK = "Take the cube to the place table."
SRC = str(Path(llmgpbt.__file__).resolve().parents[1])

# (command line before the bad option, flag, bad value, expected fragment of the message)
CASES = [
    (["evaluate", S1], "--seed", "-1", "--seed must be from 0 to 2**63 - 1, not -1"),
    (["evaluate", S1], "--seed", str(2**63), "--seed must be from 0 to 2**63 - 1"),
    (["evaluate", S1], "--seed", "1.5", "--seed must be an integer, not '1.5'"),
    (["evaluate", S1], "--episodes", "0", "--episodes must be from 1 to"),
    (["evaluate", S1], "--episodes", "10000000000", "--episodes must be from 1 to"),
    (["evaluate", S1], "--scenario", "0", "must be at least 1, not 0"),
    (["evolve"], "--seed", "-1", "--seed must be from 0"),
    (["evolve", "--method", "paper"], "--generations", "0", "--generations must be from 1 to"),
    (["evolve"], "--population", "1", "--population must be from 2 to"),
    (["evolve"], "--initial-nodes", "100000", "--initial-nodes must be from 1 to 200, not 100000"),
    (["evolve"], "--initial-nodes", "0", "--initial-nodes must be from 1 to 200, not 0"),
    (["evolve"], "--workers", "0", "--workers must be from 1 to"),
    (["evolve", "--method", "paper"], "--crossover", "1.5", "--crossover must be a number from 0 to 1"),
    (["evolve"], "--target", "nan", "--target must be a finite number"),
    (["evolve"], "--checkpoint-every", "-1", "--checkpoint-every must be at least 0, not -1"),
    (["plan", TASK], "--seed", "-1", "--seed must be from 0"),
    (["plan", TASK, "--method", "paper"], "--generations", "0", "--generations must be from 1 to"),
    (["plan", TASK], "--population", "0", "--population must be from 2 to"),
    (["plan", TASK], "--workers", "-2", "--workers must be from 1 to"),
    (["plan", TASK], "--target", "inf", "--target must be a finite number"),
    (["generate", TASK], "--batch-size", "0", "--batch-size must be"),
    (["generate", TASK], "--batch-size", "-3", "--batch-size must be"),
    (["generate", TASK], "-n", "0", "-n must be at least 1, not 0"),
    (["generate", TASK], "--seed", "-1", "--seed must be from 0"),
    (["generate", TASK], "--episodes", "0", "--episodes must be from 1 to"),
    (["generate", TASK], "--max-tokens", "0", "--max-tokens must be at least 1"),
    (["generate", TASK], "--temperature", "nan", "--temperature must be"),
    (["experiment", "exp1"], "--runs", "0", "--runs must be at least 1, not 0"),
    (["experiment", "exp1"], "--generations", "0", "--generations must be from 1 to"),
    (["experiment", "exp1"], "--seed", "-1", "--seed must be from 0"),
    (["experiment", "exp1"], "--workers", "0", "--workers must be from 1 to"),
    (["skills"], "--scenario", "x", "--scenario/-s must be an integer, not 'x'"),
    (["render-world"], "--scenario", "-4", "must be at least 1, not -4"),
]


def _id(case):
    return f"{case[0][0]} {case[1]} {case[2]}"


@pytest.mark.parametrize("before,flag,value,message", CASES, ids=[_id(c) for c in CASES])
def test_bad_number_exit_2_one_line(before, flag, value, message, capsys):
    start = time.monotonic()
    assert main([*before, flag, value]) == 2
    elapsed = time.monotonic() - start
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith(f"llmgpbt {before[0]}: error: "), err
    assert message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err and captured.out == ""
    assert elapsed < 10, f"refusing {flag} {value} took {elapsed:.1f} s: it must be refused before any work"


def _cli(*argv: str, timeout: float = 60) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("LLMGPBT_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "llmgpbt", *argv], env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("argv", [
    ["evaluate", "--seed", "-1", S1],
    ["evolve", "--initial-nodes", "100000"],
    ["evolve", "--method", "paper", "--generations", "0"],
    ["generate", "--batch-size", "-3", TASK],
])
def test_in_a_real_process_no_traceback_and_fast(argv):
    start = time.monotonic()
    proc = _cli(*argv)
    assert time.monotonic() - start < 60
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1 and proc.stdout == ""


def test_world_option_needs_key_equals_value(capsys):
    for command in (["evaluate", S1], ["skills"], ["render-world"]):
        assert main([*command, "-o", "scenario"]) == 2
        err = capsys.readouterr().err
        assert "--world-option 'scenario': expected KEY=VALUE" in err and "Traceback" not in err


@pytest.mark.parametrize("argv", [
    ["evaluate", "--trees", "a\x00b"],
    ["import", "a\x00b"],
    ["export", S1, "--out", "a\x00b"],
    ["render-world", "--out", "a\x00b"],
    ["evolve", "--method", "paper", "--out", "a\x00b"],
    ["evolve", "--method", "paper", "--init", "a\x00b"],
    ["generate", TASK, "--image", "a\x00b"],
    ["evaluate", "--trees", ""],
])
def test_file_names_no_file_system_takes(argv, capsys):
    """A NUL byte in a file name (Python raises ValueError, not OSError, for it) is bad input, not a bug."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"llmgpbt {argv[0]}: error: ") and err.count("\n") == 1
    assert "NUL byte" in err or "empty" in err
