"""Builds the compiled office-world evaluator (a plain C extension).

Before compiling, the C header ``_tables.h`` is generated from the Python
tables (the leaf codes, the geometry, the episode limits), so the C file
retypes none of them.  The build runs in an isolated environment with only
setuptools, so the table modules are not imported: their top-level
assignments are read from the source and evaluated one by one (an
assignment that needs an imported name is skipped; every value the header
needs is a literal or built from literals).  Floats are written in C's
hexadecimal notation, so C reads back the identical double.
"""

from __future__ import annotations

import ast
from pathlib import Path

from setuptools import Extension, setup

HERE = Path(__file__).resolve().parent
PKG = HERE / "src" / "llmgpbt"
OFFICE = PKG / "world" / "office"
HEADER = OFFICE / "_tables.h"


def table_values(path: Path) -> dict:
    """The module's top-level assignments that can be evaluated without its imports."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    values: dict = {}
    for stmt in tree.body:
        if isinstance(stmt, ast.Assign):
            targets, value = stmt.targets, stmt.value
        elif isinstance(stmt, ast.AnnAssign) and stmt.value is not None:
            targets, value = [stmt.target], stmt.value
        else:
            continue
        try:
            result = eval(compile(ast.Expression(value), str(path), "eval"), dict(values))  # our own source
        except NameError:
            continue  # built from an imported name: not a table
        for target in targets:
            if isinstance(target, ast.Name):
                values[target.id] = result
            elif isinstance(target, ast.Tuple) and all(isinstance(e, ast.Name) for e in target.elts):
                values.update(zip((e.id for e in target.elts), result))
    return values


def need(values: dict, path: Path, *names: str) -> list:
    missing = [n for n in names if n not in values]
    if missing:
        raise SystemExit(f"{path}: cannot read {', '.join(missing)} for the C header")
    return [values[n] for n in names]


def c_double(x: float) -> str:
    return f"({float(x).hex()})"  # exact: C99 hexadecimal floating constant


def c_array(rows) -> str:
    if isinstance(rows[0], (tuple, list)):
        return "{" + ", ".join(c_array(r) for r in rows) + "}"
    return "{" + ", ".join(c_double(v) for v in rows) + "}"


def c_leaf(name: str) -> str:
    return "L_" + name.rstrip("?").upper()


def contiguous(leaves: tuple, names, what: str) -> tuple[int, int]:
    idx = sorted(leaves.index(n) for n in names)
    if idx != list(range(idx[0], idx[-1] + 1)):
        raise SystemExit(f"_codes.LEAF_NAMES: the {what} must be consecutive (the C engine tests ranges)")
    return idx[0], idx[-1]


def leaf_lines(codes: Path, geometry: dict) -> list[str]:
    values = table_values(codes)
    close, seq, fb, par, base, leaves = need(values, codes, "CODE_CLOSE", "CODE_SEQ", "CODE_FB", "CODE_PAR",
                                             "LEAF_BASE", "LEAF_NAMES")
    first_action = next(i for i, n in enumerate(leaves) if not n.endswith("?"))
    if any(n.endswith("?") for n in leaves[first_action:]):
        raise SystemExit("_codes.LEAF_NAMES: conditions must come before actions (the C engine tests ranges)")
    moves = geometry["MOVES"]
    first_move, last_move = contiguous(leaves, moves, "moves")
    contiguous(leaves, geometry["ARM_SKILLS"], "arm skills")
    order = leaves[first_move:last_move + 1]
    return [
        f"enum {{ CODE_CLOSE = {close}, CODE_SEQ = {seq}, CODE_FB = {fb}, CODE_PAR = {par}, LEAF_BASE = {base} }};",
        "enum {",
        *(f"    {c_leaf(n)}," for n in leaves),
        "    N_LEAVES",
        "};",
        f"#define FIRST_ACTION {c_leaf(leaves[first_action])}",
        f"#define FIRST_MOVE {c_leaf(leaves[first_move])}",
        f"#define LAST_MOVE {c_leaf(leaves[last_move])}",
        "static const char *const LEAF_NAMES[N_LEAVES] = {",
        *(f'    "{n}",' for n in leaves),
        "};",
        "/* move leaf -> target pose, safe flag (index: leaf - FIRST_MOVE) */",
        f"static const double MOVE_TARGET[{len(order)}][2] = {c_array([moves[n][0] for n in order])};",
        f"static const unsigned char MOVE_SAFE[{len(order)}] = {{"
        + ", ".join(str(int(moves[n][1])) for n in order) + "};",
    ]


def geometry_lines(g: dict) -> list[str]:
    return [
        f"#define SPAWN_X {c_double(g['SPAWN'][0])}",
        f"#define SPAWN_Y {c_double(g['SPAWN'][1])}",
        f"static const double PICK_POSES[{len(g['PICK_POSES'])}][2] = {c_array(g['PICK_POSES'])};",
        f"#define PLACE_X {c_double(g['PLACE_POSE'][0])}",
        f"#define PLACE_Y {c_double(g['PLACE_POSE'][1])}",
        f"#define INIT_EST_X {c_double(g['INITIAL_ESTIMATE'][0])}",
        f"#define INIT_EST_Y {c_double(g['INITIAL_ESTIMATE'][1])}",
        f"static const double CUBE_SPAWNS[{len(g['CUBE_SPAWNS'])}][3] = {c_array(g['CUBE_SPAWNS'])};",
        f"static const double CUBE_GOAL[3] = {c_array(g['CUBE_GOAL'])};",
        f"#define SPEED {c_double(g['SPEED'])}",
        f"#define SAFE_EXTRA_PATH {c_double(g['SAFE_EXTRA_PATH'])}",
        f"#define PICK_REACH {c_double(g['PICK_REACH'])}",
    ]


def write_header() -> None:
    """Generate ``_tables.h`` (rewritten only when its text changes, so builds stay incremental)."""
    geometry_py, codes_py, engine_py = OFFICE / "_geometry.py", OFFICE / "_codes.py", PKG / "bt" / "_engine.py"
    g = table_values(geometry_py)
    need(g, geometry_py, "SPAWN", "PICK_POSES", "PLACE_POSE", "INITIAL_ESTIMATE", "CUBE_SPAWNS", "CUBE_GOAL",
         "SPEED", "SAFE_EXTRA_PATH", "PICK_REACH", "MOVES", "ARM_SKILLS")
    ticks, failures, streak = need(table_values(engine_py), engine_py, "MAX_TICKS", "MAX_FAILURES", "SUCCESS_STREAK")
    lines = [
        "/* Generated by setup.py from bt/_engine.py, world/office/_codes.py and world/office/_geometry.py.",
        " * Do not edit: change the Python tables and rebuild. */",
        "#ifndef LLMGPBT_OFFICE_TABLES_H",
        "#define LLMGPBT_OFFICE_TABLES_H",
        "",
        *leaf_lines(codes_py, g),
        "",
        *geometry_lines(g),
        "",
        "/* episode limits */",
        f"#define MAX_TICKS {int(ticks)}",
        f"#define MAX_FAILURES {int(failures)}",
        f"#define SUCCESS_STREAK {int(streak)}",
        "",
        "#endif",
        "",
    ]
    text = "\n".join(lines)
    if not HEADER.exists() or HEADER.read_text(encoding="utf-8") != text:
        HEADER.write_text(text, encoding="utf-8")


write_header()

setup(
    ext_modules=[
        Extension(
            "llmgpbt.world.office._fast",
            sources=["src/llmgpbt/world/office/_fast.c"],
            depends=["src/llmgpbt/world/office/_tables.h"],
            # no FMA contraction: the C and Python engines must round alike
            extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"],
        )
    ]
)
