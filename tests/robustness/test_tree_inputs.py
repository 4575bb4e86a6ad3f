"""Issue-12 tree inputs: every case a typed error (library) or exit 2 without a traceback (CLI), in bounded time.

Cases: a tree nested ~500 levels in compact and functional form, as TREE, in a
``--trees`` line and in ``export``; 990+ levels to ``bt.tokenize``/``bt.parse``;
1 MB and 10 MB lines; ``/dev/zero``; a UTF-8 BOM; an empty trees file.
"""

from __future__ import annotations

import os
import time

import pytest

from llmgpbt import LlmgpbtError, ParseError
from llmgpbt.bt import MAX_DEPTH, MAX_TEXT_CHARS, parse, read_tree_lines, tokenize
from llmgpbt.cli import main

DEEP_COMPACT = "s( f( " * 500 + "localise" + " )" * 1000
DEEP_FUNCTIONAL = "Sequence(Fallback(" * 500 + "localise" + "))" * 500
GOOD = "f( task_done? s( localise up ) )"


def run_cli(capsys, argv, limit=10.0):
    start = time.monotonic()
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    elapsed = time.monotonic() - start
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err, captured.err
    assert elapsed < limit, f"{argv[:2]} took {elapsed:.1f} s"
    return code, captured


# -- library ----------------------------------------------------------------------

@pytest.mark.parametrize("levels", [495, 990, 1000, 5000, 50_000])
@pytest.mark.parametrize("form", ["compact", "functional"])
def test_deep_text_is_a_parse_error(levels, form):
    text = ("s( " * levels + "a" + " )" * levels) if form == "compact" else \
        ("Sequence(" * levels + "a" + ")" * levels)
    for reader in (tokenize, parse):
        start = time.monotonic()
        with pytest.raises(ParseError) as info:
            reader(text)
        assert time.monotonic() - start < 1
        assert info.value.problems[0].kind in ("too_deep", "too_long")
        assert f"limit of {MAX_DEPTH} levels" in str(info.value) or "limit is" in str(info.value)


@pytest.mark.parametrize("megabytes", [1, 10])
def test_huge_lines_are_refused_at_once(megabytes):
    text = "s( " + "localise " * (megabytes * 1_000_000 // 9) + ")"
    start = time.monotonic()
    with pytest.raises(ParseError, match=f"the limit is {MAX_TEXT_CHARS}"):
        parse(text)
    assert time.monotonic() - start < 1


def test_200k_characters_tokenize_fast():
    # the old tokenizer was quadratic: 1.6 s here, 59 s for 1M characters
    text = "s(" + " " * 190_000 + " a" * 4000 + " )"
    start = time.monotonic()
    assert len(tokenize(text)) == 4002
    assert time.monotonic() - start < 0.5


def test_trees_file_with_bom(tmp_path):
    p = tmp_path / "bom.txt"
    p.write_text(GOOD + "\n", encoding="utf-8-sig")
    assert read_tree_lines(p)[0].text == GOOD


# -- command line -------------------------------------------------------------------

@pytest.mark.parametrize("text", [DEEP_COMPACT, DEEP_FUNCTIONAL])
def test_evaluate_deep_tree(text, capsys):
    code, captured = run_cli(capsys, ["evaluate", text])
    assert code == 2 and f"limit of {MAX_DEPTH} levels" in captured.err


@pytest.mark.parametrize("text", [DEEP_COMPACT, DEEP_FUNCTIONAL])
def test_export_deep_tree(text, capsys):
    code, captured = run_cli(capsys, ["export", "--format", "btcpp", text])
    assert code == 2 and f"limit of {MAX_DEPTH} levels" in captured.err


@pytest.mark.parametrize("text", [DEEP_COMPACT, DEEP_FUNCTIONAL])
def test_trees_file_deep_line(text, tmp_path, capsys):
    p = tmp_path / "deep.txt"
    p.write_text(GOOD + "\n" + text + "\n")
    code, captured = run_cli(capsys, ["evaluate", "--trees", str(p)])
    assert code == 2 and f"limit of {MAX_DEPTH} levels" in captured.err


@pytest.mark.parametrize("megabytes", [1, 10])
def test_trees_file_huge_line(megabytes, tmp_path, capsys):
    p = tmp_path / "big.txt"
    p.write_text("s( " + "localise " * (megabytes * 1_000_000 // 9) + ")\n")
    code, captured = run_cli(capsys, ["evaluate", "--trees", str(p)])
    assert code == 2 and "longer than the limit" in captured.err
    assert len(captured.err) < 2000  # the line is not printed back, nor hundreds of thousands of problems


def test_trees_file_dev_zero(capsys):
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    code, captured = run_cli(capsys, ["evaluate", "--trees", "/dev/zero"], limit=5)
    assert code == 2 and "limit" in captured.err


def test_trees_file_empty(tmp_path, capsys):
    p = tmp_path / "empty.txt"
    p.write_text("")
    code, captured = run_cli(capsys, ["evaluate", "--trees", str(p)])
    assert code == 2 and "holds no tree" in captured.err


def test_trees_file_bom(tmp_path, capsys):
    p = tmp_path / "bom.txt"
    p.write_text(GOOD + "\n", encoding="utf-8-sig")
    code, captured = run_cli(capsys, ["evaluate", "--trees", str(p)])
    assert code == 0, captured.err


def test_library_errors_are_typed():
    for text in (DEEP_COMPACT, DEEP_FUNCTIONAL, "x" * 2_000_000):
        with pytest.raises(LlmgpbtError):
            parse(text)
