"""``llmgpbt evolve --method paper`` (the paper's GP): summary, errors before work, SIGKILL + --resume."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import llmgpbt
from llmgpbt.cli import main
from llmgpbt.world.office import OfficeWorld

FAST = OfficeWorld().engine == "c"
SRC = str(Path(llmgpbt.__file__).resolve().parents[1])


def cli(*args):
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-m", "llmgpbt", "evolve", "--method", "paper", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_json_summary(tmp_path, capsys):
    rc = main(["evolve", "--method", "paper", "--population", "8", "--generations", "6", "--seed", "2", "--json", "--quiet",
               "--out", str(tmp_path)])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert {"best_tree", "best_fitness", "episodes", "generations", "seconds"} <= set(out)
    assert out["generations"] == 6 and isinstance(out["best_tree"], str)
    assert (tmp_path / "curve.png").exists() and (tmp_path / "records.csv").exists()


def test_init_file(tmp_path, capsys):
    f = tmp_path / "trees.txt"
    f.write_text("# LLM trees\nf( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick "
                 "move_place place ) )\n\n['s(', 'localise', 'up', ')']\n")
    assert main(["evolve", "--method", "paper", "--population", "6", "--generations", "2", "--init", str(f), "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["best_fitness"] > -15.1


@pytest.mark.parametrize("args,message", [
    (["--profile", "determinstic"], "did you mean"),
    (["--scenario", "7"], "scenario"),
    (["--crossover", "1.2"], "crossover"),
    (["--population", "1"], "population"),
    (["--init", "/nonexistent/trees.txt"], "cannot read"),
    (["--resume"], "--out"),
    (["--workers", "0"], "workers"),
])
def test_bad_options_exit_2(args, message, capsys):
    assert main(["evolve", "--method", "paper", "--generations", "1", *args]) == 2
    assert message in capsys.readouterr().err


def test_bad_init_line_number(tmp_path, capsys):
    f = tmp_path / "trees.txt"
    f.write_text("s( localise up )\n\ns( localise upp )\n")
    assert main(["evolve", "--method", "paper", "--generations", "1", "--init", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:3" in err and "did you mean" in err


def test_sigkill_then_resume_equals_uninterrupted(tmp_path):
    gens, every = ("500", "20") if FAST else ("40", "4")
    args = ["--population", "30" if FAST else "10", "--generations", gens, "--seed", "11", "--checkpoint-every",
            every, "--json", "--quiet"]
    whole = cli(*args, "--out", str(tmp_path / "whole"))
    killed_dir = tmp_path / "killed"
    proc = cli(*args, "--out", str(killed_dir))
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        ckpt = killed_dir / "checkpoint.json"
        rec = killed_dir / "records.jsonl"
        if ckpt.exists() and rec.exists() and rec.read_text().count("\n") > int(gens) // 4:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    lines = (killed_dir / "records.jsonl").read_text().count("\n")
    assert lines < int(gens) + 1
    resumed = cli(*args, "--out", str(killed_dir), "--resume")
    out_r, err_r = resumed.communicate(timeout=300)
    out_w, err_w = whole.communicate(timeout=300)
    assert resumed.returncode == 0, err_r
    assert whole.returncode == 0, err_w
    a, b = json.loads(out_r), json.loads(out_w)
    for key in ("best_tree", "best_fitness", "episodes", "generations", "distinct_trees"):
        assert a[key] == b[key]

    def records(d):
        return [{k: v for k, v in json.loads(x).items() if k != "seconds"}
                for x in (d / "records.jsonl").read_text().splitlines()]

    assert records(killed_dir) == records(tmp_path / "whole")
    assert (json.loads((killed_dir / "population.json").read_text())
            == json.loads((tmp_path / "whole" / "population.json").read_text()))
