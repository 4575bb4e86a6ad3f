"""Every command with ``--out`` refuses a path it cannot write: exit 2, one clear message, no traceback, no work.

Paths tried: an existing file where a folder is needed, a folder where a
file is needed, a missing parent folder (for a file), a path below a file,
and an unwritable folder.  The tests run as root in CI containers, and root
ignores permission bits, so "unwritable" is tested with ``/proc`` (no file
can be created there, whoever you are) and, in a forked child that becomes
user ``nobody`` (a real non-root user; skipped when the tests do not run as
root), with a folder of mode 0o555 and a path below a folder ``nobody``
cannot search.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from llmgpbt.cli import main

S1 = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"


def _plan(out):
    return ["plan", "Take the cube to the place table.", "--provider", "replay", "--responses", "unused.json",
            "--quiet", "--out", out]


#: command lines with an output folder
FOLDER_COMMANDS = {
    "plan": _plan,
    "evolve": lambda out: ["evolve", "--quiet", "--out", out],
    "experiment": lambda out: ["experiment", "exp1", "--responses", "unused.json", "--out", out],
    "experiment --runs-dir": lambda out: ["experiment", "exp1", "--responses", "unused.json", "--runs-dir", out],
}
#: command lines with an output file
FILE_COMMANDS = {
    "export": lambda out: ["export", S1, "--out", out],
    "export -f png": lambda out: ["export", S1, "-f", "png", "-O", out],
    "render-world": lambda out: ["render-world", "--out", out],
    "generate --record": lambda out: ["generate", "Take the cube to the place table.", "--provider", "replay",
                                      "--responses", "unused.json", "--record", out],
}


def _refused(argv, capsys, *fragments):
    start = time.monotonic()
    code = main(argv)
    elapsed = time.monotonic() - start
    captured = capsys.readouterr()
    assert code == 2, (argv, captured.err)
    err = captured.err
    assert err.startswith(f"llmgpbt {argv[0]}: error: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, (fragment, err)
    assert elapsed < 10, f"{argv}: {elapsed:.1f} s, the path must be checked before any work"


@pytest.fixture
def a_file(tmp_path):
    f = tmp_path / "results.txt"
    f.write_text("keep me\n")
    return f


@pytest.mark.parametrize("name", sorted(FOLDER_COMMANDS))
def test_folder_is_an_existing_file(name, a_file, capsys):
    _refused(FOLDER_COMMANDS[name](str(a_file)), capsys, repr(str(a_file)), "is a file: expected a folder")
    assert a_file.read_text() == "keep me\n"


@pytest.mark.parametrize("name", sorted(FOLDER_COMMANDS))
def test_folder_below_a_file(name, a_file, capsys):
    _refused(FOLDER_COMMANDS[name](str(a_file / "run")), capsys, "is a file, so no folder can be made below it")


@pytest.mark.parametrize("name", sorted(FOLDER_COMMANDS))
def test_folder_unwritable(name, capsys):
    _refused(FOLDER_COMMANDS[name]("/proc/llmgpbt-run"), capsys, "cannot write in '/proc'")


@pytest.mark.parametrize("name", sorted(FILE_COMMANDS))
def test_file_is_an_existing_folder(name, tmp_path, capsys):
    _refused(FILE_COMMANDS[name](str(tmp_path)), capsys, "is a folder: expected a file name")


@pytest.mark.parametrize("name", sorted(FILE_COMMANDS))
def test_file_parent_missing(name, tmp_path, capsys):
    out = tmp_path / "no" / "such" / "t.out"
    _refused(FILE_COMMANDS[name](str(out)), capsys, "does not exist")
    assert not (tmp_path / "no").exists()


@pytest.mark.parametrize("name", sorted(FILE_COMMANDS))
def test_file_below_a_file(name, a_file, capsys):
    _refused(FILE_COMMANDS[name](str(a_file / "t.out")), capsys, "is a file, not a folder")


@pytest.mark.parametrize("name", sorted(FILE_COMMANDS))
def test_file_unwritable(name, capsys):
    _refused(FILE_COMMANDS[name]("/proc/llmgpbt.out"), capsys, "cannot write in '/proc'")


def test_missing_parent_of_a_folder_is_made(tmp_path, capsys):
    """A folder's missing parents are not an error: the command creates them."""
    out = tmp_path / "a" / "b" / "run"
    assert main(["evolve", "--method", "paper", "--population", "4", "--generations", "1", "--quiet", "--json",
                 "--out", str(out)]) == 0, capsys.readouterr().err
    assert out.is_dir()


def _as_nobody(call) -> tuple[int, str]:
    """(exit status, stderr) of ``call()`` in a forked child that runs as user ``nobody``.

    Forked, not started anew: the interpreter of the test may live where
    ``nobody`` cannot read it, but the forked child already has it loaded.
    """
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        code = 99
        try:
            os.close(read)
            os.dup2(write, 2)
            sys.stderr = os.fdopen(2, "w", buffering=1)
            os.setgid(65534)
            os.setuid(65534)
            code = call()
        except BaseException:
            import traceback

            traceback.print_exc()
        finally:
            os._exit(code)
    os.close(write)
    with os.fdopen(read) as fh:
        err = fh.read()
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status), err


@pytest.mark.skipif(not hasattr(os, "fork") or not hasattr(os, "geteuid") or os.geteuid() != 0,
                    reason="needs root to become another user (as non-root, permission bits apply to every test)")
def test_unwritable_folder_as_a_non_root_user(tmp_path, capsys):
    # warm up: every module the child needs is imported before it loses access to root's files
    assert main(["export", S1, "--out", str(tmp_path / "warm.xml")]) == 0
    assert main(["render-world", "--out", str(tmp_path / "warm.png")]) == 0
    capsys.readouterr()
    # pytest's tmp_path lies below a 0o700 folder of root's: nobody can search it, another case worth a test
    code, err = _as_nobody(lambda: main(["export", S1, "--out", str(tmp_path / "t.xml")]))
    assert code == 2 and "Permission denied" in err and "Traceback" not in err, err
    public = Path(tempfile.mkdtemp(prefix="llmgpbt-nobody-"))
    try:
        os.chmod(public, 0o755)
        _locked_folder_as_nobody(public)
    finally:
        shutil.rmtree(public)


def _locked_folder_as_nobody(public: Path) -> None:
    locked = public / "locked"
    locked.mkdir()
    os.chmod(locked, 0o555)  # anyone may look inside, nobody but root may write
    for argv in (["export", S1, "--out", str(locked / "t.xml")], ["render-world", "--out", str(locked / "w.png")]):
        code, err = _as_nobody(lambda: main(argv))
        assert code == 2, err
        assert f"cannot write in {str(locked)!r}" in err and "Permission denied" in err and "Traceback" not in err
    from llmgpbt import ConfigError
    from llmgpbt.cli._common import check_out_path

    def folder() -> int:
        try:
            check_out_path(locked / "run", "folder")
        except ConfigError as exc:
            print(exc, file=sys.stderr)
            return 2
        return 0

    code, err = _as_nobody(folder)
    assert code == 2 and "cannot write in" in err
    assert not list(locked.iterdir())
    

def _full_disk_run(argv, limit):
    """``llmgpbt argv`` in a process that may write files of at most ``limit`` bytes (a full disk, as a
    file-size limit: the write fails with EFBIG "File too large")."""
    import resource
    import signal

    def limited():  # pragma: no cover - runs in the child
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    env.pop("LLMGPBT_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "llmgpbt", *argv], preexec_fn=limited, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.skipif(sys.platform != "linux", reason="file-size limits as a full disk: Linux")
@pytest.mark.parametrize("argv,name", [
    (["export", S1, "-f", "png", "--out"], "t.png"),
    (["render-world", "--out"], "w.png"),
    (["evolve", "--method", "paper", "--population", "30", "--generations", "50", "--quiet", "--out"], "run"),
])
def test_full_disk_is_a_clear_error_and_keeps_the_old_file(argv, name, tmp_path):
    target = tmp_path / name
    if name.endswith(".png"):
        target.write_bytes(b"old")
    proc = _full_disk_run([*argv, str(target)], 2000)
    assert proc.returncode == 2, proc.stderr
    assert "File too large" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    if name.endswith(".png"):
        assert target.read_bytes() == b"old", "a failed write must leave the previous file as it was"
        assert [p.name for p in tmp_path.iterdir()] == [name], "no temporary file is left behind"
