"""The code keeps the shape docs/architecture.md promises.

* layers one way only (bt <- world <- fitness <- gp; llm on bt only; pipeline
  composes; experiments and cli on top), and no module uses a private module
  of another subpackage;
* no function over 60 lines, no cyclomatic complexity over 15 (ruff C901,
  ``max-complexity`` in pyproject.toml).
"""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src" / "llmgpbt"
MAX_FUNCTION_LINES = 60

# what each subpackage may import (top-level private modules such as _errors are shared by all)
ALLOWED = {
    "bt": set(),
    "world": {"bt"},
    "fitness": {"bt", "world"},
    "gp": {"bt"},
    "llm": {"bt"},
    "export": {"bt"},
    "pipeline": {"bt", "world", "fitness", "gp", "llm", "export"},
    "experiments": {"bt", "world", "fitness", "gp", "llm", "export", "pipeline"},
    "cli": {"bt", "world", "fitness", "gp", "llm", "export", "pipeline", "experiments"},
}


def _modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        yield path, rel.parts


def _imports(path: Path, parts: tuple[str, ...]):
    """(line, absolute dotted module below llmgpbt) of every import of the package itself."""
    tree = ast.parse(path.read_text())
    package = list(parts[:-1])
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
                target = base + (node.module.split(".") if node.module else [])
                names = [a.name for a in node.names]
            elif node.module and (node.module == "llmgpbt" or node.module.startswith("llmgpbt.")):
                target = node.module.split(".")[1:]
                names = [a.name for a in node.names]
            else:
                continue
            # "from . import _x" / "from ..world import office" name modules too
            for name in names:
                yield node.lineno, target + [name] if (SRC.joinpath(*target, name + ".py").exists()
                                                      or SRC.joinpath(*target, name).is_dir()) else target
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("llmgpbt."):
                    yield node.lineno, a.name.split(".")[1:]


def test_layers_and_private_modules():
    problems = []
    for path, parts in _modules():
        if len(parts) < 2:
            continue  # top-level modules (_errors, __main__)
        own = parts[0]
        for line, target in _imports(path, parts):
            if not target or target[0] == own:
                continue
            where = f"{'/'.join(parts)}:{line}"
            if target[0].startswith("_"):
                continue  # shared top-level private modules (_errors, _io)
            if target[0] not in ALLOWED[own]:
                problems.append(f"{where}: {own} must not import {target[0]}")
            if any(p.startswith("_") for p in target[1:]):
                problems.append(f"{where}: private module {'.'.join(target)} of another subpackage")
    assert not problems, "\n".join(dict.fromkeys(problems))


def test_function_length():
    long = []
    for path, parts in _modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{'/'.join(parts)}:{node.lineno} {node.name}: {n} lines")
    assert not long, "functions over 60 lines:\n" + "\n".join(long)


def test_complexity():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.fail("ruff is a test dependency: pip install '.[test]'")
    proc = subprocess.run([ruff, "check", "--select", "C901", "--output-format", "concise", str(SRC)],
                          capture_output=True, text=True, cwd=SRC.parents[1])
    assert proc.returncode == 0, proc.stdout + proc.stderr
