"""Fuzzing the command line's tree inputs: any TREE text or --trees file gives exit 0 or 2, never a traceback.

Texts are drawn from tree-like pieces (brackets, control nodes, skill names,
list and functional forms, BOMs, NUL bytes, deep nesting) and from arbitrary
text; each goes through ``llmgpbt evaluate`` (TREE and ``--trees FILE``) and
``llmgpbt export``.
"""

from __future__ import annotations

import json
import time

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from llmgpbt.cli import main

PIECES = ["s(", "f(", "p2(", ")", "(", "[", "]", "'", ",", "localise", "up", "down", "pick", "place", "have_block?",
          "task_done?", "move_pick0", "upp", "Sequence(", "Fallback(", "Parallel(2,", "['s(',", "'localise',", "')']",
          "\ufeff", "\x00", "#", "\n", "x" * 150, "é", "?"]

tree_like = st.lists(st.sampled_from(PIECES), max_size=60).map(" ".join)
deep = st.integers(150, 2000).map(lambda n: "s( " * n + "localise" + " )" * n)
texts = st.one_of(tree_like, deep, st.text(max_size=200))

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _clean(capsys, code):
    captured = capsys.readouterr()
    assert code in (0, 2), captured.err
    assert "Traceback" not in captured.err and "internal error" not in captured.err, captured.err
    return captured


@FUZZ
@given(text=texts)
def test_evaluate_tree_argument(text, capsys):
    if text.startswith("-"):
        text = " " + text  # an option to argparse otherwise, which is another test's subject
    start = time.monotonic()
    _clean(capsys, main(["evaluate", "--json", "--", text]))
    assert time.monotonic() - start < 10


@FUZZ
@given(lines=st.lists(texts, min_size=1, max_size=5))
def test_evaluate_trees_file(lines, tmp_path_factory, capsys):
    path = tmp_path_factory.mktemp("fuzz") / "trees.txt"
    path.write_text("\n".join(lines), encoding="utf-8", errors="surrogatepass")
    start = time.monotonic()
    captured = _clean(capsys, main(["evaluate", "--json", "--trees", str(path)]))
    assert time.monotonic() - start < 20
    for line in captured.out.splitlines():
        json.loads(line)  # every row, good or bad, is one JSON object


@FUZZ
@given(text=texts)
def test_export_tree_argument(text, capsys):
    if text.startswith("-"):
        text = " " + text
    _clean(capsys, main(["export", "-f", "json", "--", text]))
