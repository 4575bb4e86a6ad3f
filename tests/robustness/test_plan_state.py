"""A plan run folder is treated as a database: locked, never overwritten silently, resumed only when it matches.

Each case: exit status 2 (or the typed error in the library), one clear
message, no traceback, in bounded time.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from llmgpbt import ConfigError
from llmgpbt.cli import main
from llmgpbt.llm.testing import ScriptedProvider
from llmgpbt.pipeline import PlanConfig, plan

GOOD = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"


@pytest.fixture
def rec(tmp_path):
    path = tmp_path / "rec.json"
    path.write_text(json.dumps({"world": "office", "scenario": 1, "responses": [GOOD] * 3}))
    return str(path)


def plan_args(rec, out, *extra):
    return ["plan", "Take the cube to the place table.", "--provider", "replay", "--responses", rec,
            "--population", "6", "--method", "paper", "--generations", "15", "--reevaluate", "2", "--quiet",
            "--out", str(out), *extra]


def run_cli(args, capsys):
    code = main(args)
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err
    return code, cap.out, cap.err


def test_out_is_a_file_or_below_a_file(tmp_path, rec, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for out in (afile, afile / "sub"):
        code, _, err = run_cli(plan_args(rec, out), capsys)
        assert code == 2 and "is a file" in err
    assert afile.read_text() == "x"


def test_an_existing_run_is_not_overwritten_without_force(tmp_path, rec, capsys):
    out = tmp_path / "run"
    assert run_cli(plan_args(rec, out, "--seed", "1"), capsys)[0] == 0
    first = (out / "summary.json").read_text()
    gp_first = (out / "gp" / "settings.json").read_text()
    # a second seed into the same folder: refused, the first run intact
    code, _, err = run_cli(plan_args(rec, out, "--seed", "2"), capsys)
    assert code == 2 and "holds a run" in err and "--force" in err and "--resume" in err
    assert (out / "summary.json").read_text() == first
    assert json.loads((out / "settings.json").read_text())["config"]["seed"] == 1
    # --force overwrites it, the search's folder included
    assert run_cli(plan_args(rec, out, "--seed", "2", "--force"), capsys)[0] == 0
    assert json.loads((out / "settings.json").read_text())["config"]["seed"] == 2
    assert (out / "gp" / "settings.json").read_text() != gp_first
    assert (out / "summary.json").read_text() != first


def test_resume_of_a_folder_without_a_run_is_an_error(tmp_path, rec, capsys):
    (tmp_path / "empty").mkdir()
    for out in (tmp_path / "empty", tmp_path / "missing"):
        code, _, err = run_cli(plan_args(rec, out, "--resume"), capsys)
        assert code == 2 and "holds no run" in err
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize("change, named", [
    (["--seed", "1"], "config.seed: 0 in the run, 1 now"),
    (["--scenario", "2"], "world_options.scenario"),
    (["--method", "refine"], "config.method: paper in the run, refine now"),
])
def test_resume_with_other_settings_names_the_setting(tmp_path, rec, capsys, change, named):
    out = tmp_path / "run"
    assert run_cli(plan_args(rec, out), capsys)[0] == 0
    args = plan_args(rec, out, "--resume")
    if change[:2] == ["--method", "refine"]:
        args = [a for a in args if a not in ("--generations", "15")]
        args[args.index("paper")] = "refine"
    else:
        args += change
    code, _, err = run_cli(args, capsys)
    assert code == 2 and "cannot resume" in err and named in err


def test_resume_with_another_task_names_it(tmp_path):
    out = tmp_path / "run"
    cfg = PlanConfig(population=4, generations=5, patience=None, method="paper", reevaluate=1)
    prov = ScriptedProvider(lambda req: [GOOD] * req.n)
    plan("office", {}, "first task", prov, cfg, out=out)
    with pytest.raises(ConfigError, match="task: first task in the run, second task now"):
        plan("office", {}, "second task", prov, cfg, out=out, resume=True)


def test_a_finished_run_resumed_gives_the_same_result(tmp_path, rec, capsys):
    out = tmp_path / "run"
    code, first, _ = run_cli(plan_args(rec, out, "--json"), capsys)
    assert code == 0
    code, again, _ = run_cli(plan_args(rec, out, "--json", "--resume"), capsys)
    assert code == 0
    keys = ("best_tree", "best_fitness", "episodes", "generations", "reevaluated")
    a, b = json.loads(first), json.loads(again)
    assert {k: a[k] for k in keys} == {k: b[k] for k in keys}


def test_a_second_plan_into_the_same_folder_is_refused_and_names_the_holder(tmp_path, rec, capsys):
    out = tmp_path / "run"
    holder = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(f"""
            import sys
            from llmgpbt._lock import FolderLock
            lock = FolderLock({str(out)!r}, "plan run")
            lock.acquire()
            print("locked", flush=True)
            sys.stdin.read()
        """)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        code, _, err = run_cli(plan_args(rec, out), capsys)
        assert code == 2 and "in use" in err and f"pid {holder.pid}" in err
        assert not (out / "settings.json").exists()
    finally:
        holder.stdin.close()
        holder.wait(timeout=20)
    assert run_cli(plan_args(rec, out), capsys)[0] == 0  # the lock ends with its holder


@pytest.mark.parametrize("task", ["", "   "])
@pytest.mark.parametrize("command", ["plan", "generate"])
def test_an_empty_task_is_an_error_before_any_llm_call(tmp_path, capsys, task, command):
    code, _, err = run_cli([command, task, "--provider", "replay", "--responses", "none.json",
                            *(["--out", str(tmp_path / "r")] if command == "plan" else [])], capsys)
    assert code == 2 and "TASK is empty: give a task, or omit it to use the world's default task" in err
    assert "LLM provider" not in err  # refused before the LLM is even chosen
    assert not (tmp_path / "r").exists()


def test_an_omitted_task_is_the_worlds_own(tmp_path, capsys, rec):
    code, _, _ = run_cli(plan_args(rec, tmp_path / "r")[:1] + plan_args(rec, tmp_path / "r")[2:], capsys)
    assert code == 0
    from llmgpbt.world import make_world

    assert json.loads((tmp_path / "r" / "settings.json").read_text())["task"] == make_world("office").default_task


@pytest.mark.skipif(not hasattr(signal, "SIGXFSZ"), reason="needs RLIMIT_FSIZE")
def test_a_full_disk_is_a_clear_error(tmp_path, rec):
    out = tmp_path / "run"
    script = textwrap.dedent(f"""
        import resource, signal, sys
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond the limit then fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (3000, 3000))
        from llmgpbt.cli import main
        sys.exit(main({plan_args(rec, out)!r}))
    """)
    env = dict(os.environ, LLMGPBT_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "too large" in proc.stderr.lower()


@pytest.mark.parametrize("method", ["refine", "paper"])
def test_evolve_refuses_to_overwrite_and_to_resume_nothing_with_either_method(tmp_path, capsys, method):
    out = tmp_path / "run"
    args = ["evolve", "--method", method, "--budget", "1500", "--quiet", "--reevaluate", "1", "--out", str(out)]
    assert run_cli(args + ["--json"], capsys)[0] == 0
    code, _, err = run_cli(args, capsys)
    assert code == 2 and "holds a run" in err and "--force" in err
    assert run_cli(args + ["--force"], capsys)[0] == 0
    (tmp_path / "empty").mkdir()
    code, _, err = run_cli(args[:-1] + [str(tmp_path / "empty"), "--resume"], capsys)
    assert code == 2 and "holds no run" in err


class _Killed(BaseException):
    """Stands for a SIGKILL in the middle of the search."""


@pytest.mark.parametrize("method", ["refine", "paper"])
def test_a_killed_plan_resumes_to_the_result_of_an_uninterrupted_one(tmp_path, method):
    extra = {"generations": 40} if method == "paper" else {"episode_budget": 3000}
    cfg = PlanConfig(population=6, patience=None, method=method, reevaluate=2, checkpoint_every=5, **extra)
    prov = ScriptedProvider(lambda req: [GOOD.replace("up ", "")] * req.n)
    whole = plan("office", {}, "task", prov, cfg, out=tmp_path / "whole")
    steps = [0]

    def kill_after_some(record):
        steps[0] += 1
        if steps[0] == 12:
            raise _Killed

    with pytest.raises(_Killed):
        plan("office", {}, "task", prov, cfg, out=tmp_path / "cut", progress=kill_after_some)
    assert not (tmp_path / "cut" / "summary.json").exists()
    again = plan("office", {}, "task", prov, cfg, out=tmp_path / "cut", resume=True)
    assert (again.best_tree, again.best_fitness, again.episodes, again.curve) == (
        whole.best_tree, whole.best_fitness, whole.episodes, whole.curve)
    assert json.loads((tmp_path / "cut" / "summary.json").read_text())["best_fitness"] == whole.best_fitness
