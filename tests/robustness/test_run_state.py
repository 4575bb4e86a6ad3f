"""Run folders as databases: lock, overwrite refusal, checked checkpoints, resume, write failures, size.

Library level: each damaged or mismatched folder is a typed ConfigError
naming what is wrong, and the folder is left as it was (nothing already
written is lost).  Command line: exit 2 and no traceback.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import llmgpbt
from llmgpbt import ConfigError
from llmgpbt.gp import GPParams, NodeSet, RunOptions, evolve

SRC = str(Path(llmgpbt.__file__).resolve().parents[1])
NODES = NodeSet(("a", "b", "c", "d"), ("x?", "y?"))
PARAMS = GPParams(population=10, generations=24)
EVERY = 4


def toy(tokens, seed):
    n = sum(1 for t in tokens if t != ")")
    return -abs(n - 9) - 0.3 * tokens.count("a") + 0.2 * tokens.count("x?") + (seed % 1000) * 1e-6


class Dies:
    """A toy evaluation that raises after ``after`` calls: a crash in the middle of a generation."""

    def __init__(self, after):
        self.after, self.n = after, 0

    def __call__(self, tokens, seed):
        self.n += 1
        if self.n > self.after:
            raise KeyboardInterrupt("killed")
        return toy(tokens, seed)


def gp(out, evaluate=toy, params=PARAMS, seed=5, **run):
    run.setdefault("checkpoint_every", EVERY)
    return evolve(None, evaluate, params=params, rng=seed, nodes=NODES, run=RunOptions(out=str(out), **run))


def strip(records):
    return [{k: v for k, v in r.items() if k != "seconds"} for r in records]


@pytest.fixture(scope="module")
def whole():
    return evolve(None, toy, params=PARAMS, rng=5, nodes=NODES)


@pytest.fixture
def killed(tmp_path):
    """A run killed mid-way, with checkpoints."""
    with pytest.raises(KeyboardInterrupt):
        gp(tmp_path / "run", Dies(400))
    return tmp_path / "run"


def snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.name != "lock"}


def edit_checkpoint(folder: Path, change) -> None:
    path = folder / "checkpoint.json"
    state = json.loads(path.read_text())
    state = change(state)
    path.write_text(json.dumps(state))


def test_killed_run_resumes_exactly(killed, whole):
    log = []
    again = gp(killed, resume=True, log=log.append)
    assert strip(again.records) == strip(whole.records) and again.population == whole.population
    assert again.episodes == whole.episodes and again.distinct_trees == whole.distinct_trees
    assert log and log[0].startswith(f"resuming {killed} at generation ") and "episodes" in log[0]
    assert again.resumed == log[0]
    lines = [json.loads(x) for x in (killed / "records.jsonl").read_text().splitlines()]
    assert strip(lines) == strip(whole.records)


def test_checkpoint_every_0_on_resume_keeps_the_runs_cadence(killed, whole):
    again = gp(killed, resume=True, checkpoint_every=0)
    assert strip(again.records) == strip(whole.records)


def test_finished_run_resume_returns_its_result(tmp_path, whole):
    gp(tmp_path)
    assert not (tmp_path / "journal.bin").exists()  # a finished run needs no fitness journal
    log = []
    again = gp(tmp_path, resume=True, log=log.append)
    assert again.best_tree == whole.best_tree and again.episodes == whole.episodes
    assert again.distinct_trees == whole.distinct_trees and "nothing to resume" in log[0]


BAD_CHECKPOINTS = {
    "only a version": (lambda s: {"version": s["version"]}, "offsets"),
    "an old version": (lambda s: {"version": 1}, "version"),
    "not an object": (lambda s: [1, 2], "JSON object"),
    "rng null": (lambda s: dict(s, rng=None), "'rng'"),
    "rng garbage": (lambda s: dict(s, rng=[3, [1, 2], None]), "'rng'"),
    "population an integer": (lambda s: dict(s, population=7), "'population'"),
    "generation text": (lambda s: dict(s, generation="x"), "'generation'"),
    "fitness shortened": (lambda s: dict(s, fitness=s["fitness"][:-1]), "'fitness'"),
    "offsets missing": (lambda s: {k: v for k, v in s.items() if k != "offsets"}, "'offsets'"),
    "negative offset": (lambda s: dict(s, offsets=dict(s["offsets"], **{"records.jsonl": -5})), "records.jsonl"),
    "unknown token": (lambda s: dict(s, population=[["s(", "rm -rf /", "a", ")"]] + s["population"][1:]),
                      "rm -rf /"),
    "edited generation": (lambda s: dict(s, generation=s["generation"] + 1), "checksum"),
    "edited best": (lambda s: dict(s, best=-0.0), "checksum"),
    "edited episodes": (lambda s: dict(s, episodes=s["episodes"] + 1), "checksum"),
}


@pytest.mark.parametrize("case", sorted(BAD_CHECKPOINTS))
def test_damaged_checkpoint_is_a_clear_error_and_changes_nothing(killed, case):
    change, words = BAD_CHECKPOINTS[case]
    edit_checkpoint(killed, change)
    before = snapshot(killed)
    with pytest.raises(ConfigError, match="(?s)" + __import__("re").escape(words)):
        gp(killed, resume=True)
    assert snapshot(killed) == before


def _edit_records(folder):
    path = folder / "records.jsonl"
    lines = path.read_text().splitlines()
    rec = json.loads(lines[1])
    rec["best_fitness"] = -0.0
    lines[1] = json.dumps(rec)
    path.write_text("\n".join(lines) + "\n")


def _edit_journal(folder):
    path = folder / "checkpoint.json"
    state = json.loads(path.read_text())
    tail = state["journal_tail"]
    state["journal_tail"] = tail[:40] + ("A" if tail[40] != "A" else "B") + tail[41:]
    path.write_text(json.dumps(state))


def _edit_settings(folder):
    path = folder / "settings.json"
    settings = json.loads(path.read_text())
    settings["seed"] = 8
    path.write_text(json.dumps(settings))


@pytest.mark.parametrize("edit,words", [
    (_edit_records, "checksum"),
    (_edit_journal, "journal"),
    (lambda d: (d / "settings.json").unlink(), "settings.json is missing"),
    (lambda d: (d / "records.jsonl").unlink(), "records.jsonl is missing"),
    (_edit_settings, "settings.json was changed"),
])
def test_edited_files_are_detected(killed, edit, words):
    edit(killed)
    before = snapshot(killed)
    with pytest.raises(ConfigError, match=words):
        gp(killed, resume=True, seed=8 if edit is _edit_settings else 5)
    assert snapshot(killed) == before


def test_settings_mismatch_names_the_setting_and_both_values(killed):
    with pytest.raises(ConfigError, match=r"params\.population: 10 in the run, 12 now"):
        gp(killed, params=GPParams(population=12, generations=24), resume=True)
    with pytest.raises(ConfigError, match=r"seed: 5 in the run, 6 now"):
        gp(killed, seed=6, resume=True)


def test_resume_needs_a_run(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        gp(tmp_path / "missing", resume=True)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="holds no run"):
        gp(tmp_path / "empty", resume=True)
    gp(tmp_path / "nockpt", checkpoint_every=0)
    with pytest.raises(ConfigError, match="no checkpoint"):
        gp(tmp_path / "nockpt", resume=True)


def test_existing_run_is_not_overwritten_without_force(tmp_path, whole):
    gp(tmp_path, seed=5)
    before = snapshot(tmp_path)
    with pytest.raises(ConfigError, match=r"holds a run \(started .*\); pass --force to overwrite it or --resume"):
        gp(tmp_path, seed=6)
    assert snapshot(tmp_path) == before
    res = gp(tmp_path, seed=5, force=True)
    assert res.best_tree == whole.best_tree


HOLDER = textwrap.dedent("""
    import sys, time
    from llmgpbt._lock import FolderLock
    lock = FolderLock(sys.argv[1])
    lock.acquire()
    print("locked", flush=True)
    time.sleep(60)
""")


def _env():
    return dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))


@pytest.fixture
def held(tmp_path):
    folder = tmp_path / "held"
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(folder)], env=_env(), stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        yield folder, proc.pid
    finally:
        proc.kill()
        proc.wait()


def test_second_writer_is_refused_at_once_naming_the_holder(held):
    folder, pid = held
    t0 = time.monotonic()
    with pytest.raises(ConfigError, match=rf"in use by another run: pid {pid} on .* since "):
        gp(folder)
    with pytest.raises(ConfigError, match=f"pid {pid}"):
        gp(folder, resume=True)
    assert time.monotonic() - t0 < 5
    assert sorted(p.name for p in folder.iterdir()) == ["lock"]


def test_lock_is_released_when_the_holder_dies(held, whole):
    folder, pid = held
    os.kill(pid, 9)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            res = gp(folder)
            break
        except ConfigError:
            time.sleep(0.05)
    assert res.best_tree == whole.best_tree


def test_cli_second_writer_exit_2(held, capsys):
    from llmgpbt.cli import main

    folder, pid = held
    assert main(["evolve", "--method", "paper", "--population", "6", "--generations", "2", "--quiet",
                 "--out", str(folder)]) == 2
    err = capsys.readouterr().err
    assert f"pid {pid}" in err and "Traceback" not in err


FULL_DISK = textwrap.dedent("""
    import resource, sys
    sys.path.insert(0, sys.argv[2])
    from test_run_state import gp, LONG
    from llmgpbt import ConfigError
    resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[3]), int(sys.argv[3])))
    try:
        gp(sys.argv[1], params=LONG)
    except ConfigError as exc:
        print(exc)
        sys.exit(3)
""")


LONG = GPParams(population=10, generations=200)


def test_full_disk_is_a_clear_error_and_the_last_checkpoint_resumes(tmp_path):
    whole = evolve(None, toy, params=LONG, rng=5, nodes=NODES)
    folder = tmp_path / "run"
    # records.jsonl grows past the file-size limit part-way through the run (the checkpoint is smaller)
    limit = 16_000
    proc = subprocess.run([sys.executable, "-c", FULL_DISK, str(folder), str(Path(__file__).parent), str(limit)],
                          env=_env(), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stderr
    assert "cannot write" in proc.stdout and "File too large" in proc.stdout and "Traceback" not in proc.stderr
    assert len((folder / "records.jsonl").read_bytes()) <= limit
    again = gp(folder, params=LONG, resume=True)
    assert strip(again.records) == strip(whole.records)


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_read_only_folder_is_a_clear_error(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(ConfigError, match="cannot"):
            gp(folder)
    finally:
        folder.chmod(0o700)


def test_cli_damaged_checkpoint_exit_2_no_traceback(tmp_path, capsys):
    from llmgpbt.cli import main

    args = ["evolve", "--method", "paper", "--population", "6", "--generations", "6", "--seed", "2",
            "--checkpoint-every", "2", "--quiet", "--json", "--out", str(tmp_path)]
    assert main(args) == 0
    capsys.readouterr()
    edit_checkpoint(tmp_path, lambda s: {"version": s["version"]})
    assert main(args + ["--resume"]) == 2
    err = capsys.readouterr().err
    assert "offsets" in err and "Traceback" not in err
    assert main(args) == 2  # the run is there: no silent overwrite
    assert "--force" in capsys.readouterr().err
    assert main(["evolve", "--method", "paper", "--generations", "2", "--quiet", "--resume",
                 "--out", str(tmp_path / "nothing")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_folder_of_a_long_run_stays_small(tmp_path):
    """Scenario 1, the paper's settings: 1000 generations measured, extrapolated to 8000 (<= 5 MB).

    Measured once at 8000 generations (seed 3): 3.38 MB finished, 4.96 MB at most while running.
    """
    from llmgpbt.pipeline import WorldFitness

    fit = WorldFitness("office", {"scenario": 1})
    gens = 1000
    sizes = []

    def size():
        return sum(p.stat().st_size for p in tmp_path.iterdir())

    def progress(rec):
        if rec["generation"] == gens - 1:  # the folder at its largest: journal and records, before the end
            sizes.append(size())

    evolve(None, fit, params=GPParams(generations=gens), rng=3, nodes=fit.nodes,
           run=RunOptions(out=str(tmp_path), checkpoint_every=100, progress=progress))
    final = size()
    assert not (tmp_path / "journal.bin").exists()
    assert final * 8000 / gens <= 5_000_000
    # while it runs: records and journal (about 5 bytes per distinct tree); measured at 8000: 4.96 MB
    assert sizes[0] * 8000 / gens <= 5_000_000


def test_out_is_a_file(tmp_path):
    path = tmp_path / "file"
    path.write_text("not a folder")
    with pytest.raises(ConfigError, match="cannot use"):
        gp(path)
    assert path.read_text() == "not a folder"


UNWRITABLE = textwrap.dedent("""
    import os, sys
    sys.path.insert(0, sys.argv[2])
    from test_run_state import gp  # imported as root: the unprivileged user may not read the venv
    from llmgpbt import ConfigError
    os.setgid(65534)
    os.setuid(65534)
    try:
        gp(sys.argv[1])
    except ConfigError as exc:
        print(exc)
        sys.exit(3)
""")


@pytest.mark.skipif(os.geteuid() != 0, reason="drops root privileges to act as an unprivileged user")
def test_unwritable_folder_is_a_clear_error(tmp_path):
    folder = tmp_path / "root-owned"
    folder.mkdir()
    folder.chmod(0o755)
    tmp_path.chmod(0o755)
    proc = subprocess.run([sys.executable, "-c", UNWRITABLE, str(folder), str(Path(__file__).parent)],
                          env=_env(), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert "Permission denied" in proc.stdout and "Traceback" not in proc.stderr
    assert list(folder.iterdir()) == []


CLI_RUN = ["evolve", "--method", "paper", "--population", "6", "--generations", "6", "--seed", "2",
           "--checkpoint-every", "2", "--quiet", "--json"]


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    from llmgpbt.cli import main

    folder = tmp_path_factory.mktemp("cli") / "run"
    assert main(CLI_RUN + ["--out", str(folder)]) == 0
    return folder


@pytest.mark.parametrize("case", sorted(BAD_CHECKPOINTS))
def test_cli_resume_of_a_damaged_checkpoint_exit_2(cli_run, tmp_path, case, capsys):
    import shutil

    from llmgpbt.cli import main

    folder = tmp_path / "run"
    shutil.copytree(cli_run, folder)
    capsys.readouterr()
    edit_checkpoint(folder, BAD_CHECKPOINTS[case][0])
    before = snapshot(folder)
    assert main(CLI_RUN + ["--out", str(folder), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and ("checkpoint" in err or "cannot resume" in err), err
    assert snapshot(folder) == before


def test_run_lock_context_manager_and_worker_processes(tmp_path):
    from llmgpbt._lock import FolderLock, run_lock
    from llmgpbt.gp import ProcessPoolMap

    with ProcessPoolMap(2) as pool:
        with run_lock(tmp_path) as lock:
            assert lock.held
            with pytest.raises(ConfigError, match=f"pid {os.getpid()}"):
                FolderLock(tmp_path).acquire()  # a second writer in the same process too
            assert pool(abs, [-1, -2, -3]) == [1, 2, 3]  # workers forked while the lock is held
        again = FolderLock(tmp_path)
        again.acquire()  # the workers do not keep the folder locked
        again.release()


def test_cli_full_disk_exit_2_and_resume(tmp_path):
    import resource

    folder = tmp_path / "run"
    args = [sys.executable, "-m", "llmgpbt", "evolve", "--method", "paper", "--generations", "400", "--seed", "4",
            "--checkpoint-every", "25", "--quiet", "--json", "--out", str(folder)]

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (60_000, 60_000))

    proc = subprocess.run(args, env=_env(), capture_output=True, text=True, timeout=300, preexec_fn=limit)
    assert proc.returncode == 2, proc.stderr
    assert "File too large" in proc.stderr and "Traceback" not in proc.stderr
    resumed = subprocess.run(args + ["--resume"], env=_env(), capture_output=True, text=True, timeout=300)
    whole = subprocess.run(args[:-1] + [str(tmp_path / "whole")], env=_env(), capture_output=True, text=True,
                           timeout=300)
    assert resumed.returncode == 0 == whole.returncode, resumed.stderr + whole.stderr
    a, b = json.loads(resumed.stdout), json.loads(whole.stdout)
    assert (a["best_tree"], a["best_fitness"], a["episodes"]) == (b["best_tree"], b["best_fitness"], b["episodes"])


def test_cli_resume_with_other_settings_names_them(cli_run, tmp_path, capsys):
    import shutil

    from llmgpbt.cli import main

    folder = tmp_path / "run"
    shutil.copytree(cli_run, folder)
    capsys.readouterr()
    before = snapshot(folder)
    assert main(CLI_RUN + ["--out", str(folder), "--resume", "--scenario", "2", "--seed", "3"]) == 2
    err = capsys.readouterr().err
    assert "settings.world_options.scenario: not set in the run, 2 now" in err  # the run used the default
    assert "seed: 2 in the run, 3 now" in err
    assert "Traceback" not in err and snapshot(folder) == before
