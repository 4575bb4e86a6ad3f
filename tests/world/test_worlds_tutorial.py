"""docs/worlds.md is a tutorial that works: its marked code blocks are extracted and run.

``<!-- file: NAME -->`` before a block: the block is saved as NAME;
``<!-- run -->``: the block is run (python or bash) in the folder of those files.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).parents[2] / "docs" / "worlds.md"
BLOCK = re.compile(r"<!-- (file: (?P<name>\S+)|run) -->\n```(?P<lang>\w+)\n(?P<code>.*?)```", re.S)


def blocks():
    return [(m.group("name"), m.group("lang"), m.group("code")) for m in BLOCK.finditer(DOC.read_text())]


@pytest.fixture
def project(tmp_path):
    for name, _lang, code in blocks():
        if name:
            (tmp_path / name).write_text(code)
    return tmp_path


def _env(project: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(project), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["MPLBACKEND"] = "Agg"
    return env


def test_the_tutorial_has_its_files_and_steps():
    kinds = [(name, lang) for name, lang, _ in blocks()]
    assert {("kitchen.yaml", "yaml"), ("kitchen.py", "python"), ("lamp.yaml", "yaml")} <= set(kinds)
    assert sum(1 for name, _ in kinds if name is None) >= 4


@pytest.mark.parametrize("index", [i for i, (name, _l, _c) in enumerate(blocks()) if name is None])
def test_run_block(project, index):
    _name, lang, code = blocks()[index]
    cmd = [sys.executable, "-c", code] if lang == "python" else ["bash", "-euo", "pipefail", "-c", code]
    proc = subprocess.run(cmd, cwd=project, env=_env(project), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr, proc.stderr


def test_catalogue_is_found_beside_the_module_from_any_folder(project):
    elsewhere = project / "elsewhere"
    elsewhere.mkdir()
    code = "from llmgpbt.world import make_world; print(make_world('kitchen:Kitchen').catalogue.names)"
    proc = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, env=_env(project), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "switch_on" in proc.stdout


def test_the_bug_the_checker_catches(project):
    """The kitchen whose switch_on forgets to switch the kettle on: warned about, as the tutorial says."""
    source = (project / "kitchen.py").read_text()
    assert "        self.kettle_on = True\n" in source
    (project / "kitchen.py").write_text(source.replace("        self.kettle_on = True\n", ""))
    code = ("import warnings\nfrom llmgpbt.world import WorldCheckWarning, check_world, make_world\n"
            "with warnings.catch_warnings(record=True) as w:\n    warnings.simplefilter('always')\n"
            "    assert check_world(make_world('kitchen:Kitchen')) == []\n"
            "assert any(issubclass(x.category, WorldCheckWarning) and 'is the goal reachable' in str(x.message) "
            "for x in w), [str(x.message) for x in w]\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=project, env=_env(project), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
