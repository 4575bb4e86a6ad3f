"""The shared option layer: numbers, world options, tree inputs, output paths, progress."""

from __future__ import annotations

import argparse
import io

import pytest
from hypothesis import given
from hypothesis import strategies as st

from llmgpbt import ConfigError
from llmgpbt.cli import _common as common


def _parser(*adders):
    p = common.CliParser(prog="llmgpbt test")
    for add in adders:
        add(p)
    return p


# -- numbers ---------------------------------------------------------------------------------------------------


@given(st.integers(min_value=-10**20, max_value=10**20), st.integers(-50, 50), st.integers(0, 100))
def test_bounded_int_accepts_exactly_the_range(value, low, width):
    high = low + width
    parse = common.bounded_int(low, high)
    if low <= value <= high:
        assert parse(str(value)) == value
    else:
        with pytest.raises(argparse.ArgumentTypeError, match=f"must be from {low} to {high}, not {value}"):
            parse(str(value))


@given(st.text(max_size=12))
def test_bounded_int_refuses_non_integers_with_the_text(text):
    try:
        int(text.strip(), 10)
    except ValueError:
        with pytest.raises(argparse.ArgumentTypeError, match="must be an integer"):
            common.positive_int(text)


def test_seed_range_and_messages():
    assert common.seed_int("0") == 0 and common.seed_int(str(2**63 - 1)) == 2**63 - 1
    for bad in ("-1", str(2**63), "1.5", "nan", ""):
        with pytest.raises(argparse.ArgumentTypeError, match="must be"):
            common.seed_int(bad)
    with pytest.raises(argparse.ArgumentTypeError, match=r"from 0 to 2\*\*63 - 1, not -1"):
        common.seed_int("-1")


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_fraction_accepts_exactly_zero_to_one(x):
    if 0.0 <= x <= 1.0:
        assert common.fraction(repr(x)) == x
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            common.fraction(repr(x))


def test_positive_float_refuses_zero_inf_nan():
    assert common.positive_float("0.5") == 0.5
    for bad in ("0", "-1", "inf", "nan", "x"):
        with pytest.raises(argparse.ArgumentTypeError):
            common.positive_float(bad)


def test_parser_error_is_one_line_naming_the_flag(capsys):
    p = _parser(lambda p: p.add_argument("--generations", type=common.generations_int))
    with pytest.raises(SystemExit) as exc:
        p.parse_args(["--generations", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("llmgpbt test: error: --generations must be from 1 to ")


# -- world options ---------------------------------------------------------------------------------------------


def test_world_options_one_spelling_with_short_o():
    p = _parser(common.add_world_options)
    args = p.parse_args(["-o", "profile=stochastic-1", "--world-option", "x=[1, 2]", "-s", "2", "-o", "y=a=b"])
    assert args.world == "office"
    assert common.world_options(args) == {"scenario": 2, "profile": "stochastic-1", "x": [1, 2], "y": "a=b"}
    args = p.parse_args(["-o", "profile=stochastic-1", "-o", "engine=python"])
    assert common.world_from_args(args).options["profile"] == "stochastic-1"


def test_world_options_defaults_are_the_worlds_own():
    p = _parser(common.add_world_options)
    args = p.parse_args([])
    assert common.world_options(args) == {}
    world = common.world_from_args(args)
    assert (world.name, world.options["scenario"], world.options["profile"], world.options["skills"]) == (
        "office", 1, "deterministic", "minimal")


def test_world_options_errors():
    p = _parser(common.add_world_options)
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        common.world_options(p.parse_args(["-o", "novalue"]))
    with pytest.raises(ConfigError, match="given twice"):
        common.world_options(p.parse_args(["--scenario", "2", "-o", "scenario=3"]))
    with pytest.raises(ConfigError, match="chosen with --world"):
        common.world_options(p.parse_args(["-o", "name=door"]))


def test_optional_world_is_none_without_world():
    p = _parser(lambda p: common.add_world_options(p, default=None))
    assert common.world_from_args(p.parse_args([])) is None
    assert common.world_from_args(p.parse_args(["-w", "door"])).name == "door"


# -- tree inputs -----------------------------------------------------------------------------------------------


def test_tree_inputs_one_of_tree_or_file(tmp_path):
    p = _parser(common.add_tree_inputs)
    with pytest.raises(ConfigError, match="either a TREE or --trees FILE"):
        common.tree_inputs(p.parse_args([]))
    f = tmp_path / "t.txt"
    f.write_text("s( a b )\n")
    with pytest.raises(ConfigError, match="either a TREE or --trees FILE"):
        common.tree_inputs(p.parse_args(["s( a )", "--trees", str(f)]))
    with pytest.raises(ConfigError, match="TREE is empty"):
        common.tree_inputs(p.parse_args(["  "]))
    (item,) = common.tree_inputs(p.parse_args(["s( a )"]))
    assert (item.line_no, item.text) == (0, "s( a )")
    (item,) = common.tree_inputs(p.parse_args(["--trees", str(f)]))
    assert (item.line_no, item.text) == (1, "s( a b )")


def test_read_tree_spec_text_file_json_xml(tmp_path):
    from llmgpbt.bt import to_compact
    from llmgpbt.export import to_btcpp_xml, to_json

    tree = "f( a? s( b c ) )"
    assert to_compact(common.read_tree_spec(tree)) == tree
    for name, text in (("t.txt", "\ufeff" + tree + "\n"), ("t.json", to_json(tree)), ("t.xml", to_btcpp_xml(tree))):
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        assert to_compact(common.read_tree_spec(str(path))) == tree
    with pytest.raises(ConfigError, match="no such file, and not a tree text"):
        common.read_tree_spec(str(tmp_path / "missing"))


# -- output paths ----------------------------------------------------------------------------------------------


def test_check_out_path_folder(tmp_path):
    assert common.check_out_path(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert common.check_out_path(tmp_path) == tmp_path
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ConfigError, match="is a file: expected a folder"):
        common.check_out_path(f)
    with pytest.raises(ConfigError, match="is a file, so no folder can be made below it"):
        common.check_out_path(f / "sub" / "dir")
    with pytest.raises(ConfigError, match="cannot write in '/proc'"):
        common.check_out_path("/proc/llmgpbt-run")
    assert not list(tmp_path.glob(".llmgpbt-probe-*")), "the write probe leaves nothing behind"


def test_check_out_path_file(tmp_path):
    assert common.check_out_path(tmp_path / "a.xml", "file") == tmp_path / "a.xml"
    with pytest.raises(ConfigError, match="is a folder: expected a file name"):
        common.check_out_path(tmp_path, "file")
    with pytest.raises(ConfigError, match="does not exist"):
        common.check_out_path(tmp_path / "missing" / "a.xml", "file")
    (tmp_path / "f").write_text("x")
    with pytest.raises(ConfigError, match="is a file, not a folder"):
        common.check_out_path(tmp_path / "f" / "a.xml", "file", flag="--record")
    with pytest.raises(ConfigError, match="^--out: expected a file path"):
        common.check_out_path("", "file")


def test_add_out_option_checks_when_parsing(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    p = _parser(lambda p: common.add_out_option(p, "folder"))
    assert p.parse_args(["--out", str(tmp_path / "run")]).out == tmp_path / "run"
    with pytest.raises(SystemExit):
        p.parse_args(["--out", str(f)])
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--out {str(f)!r} is a file: expected a folder" in err


# -- progress --------------------------------------------------------------------------------------------------


class _Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_progress_lines_show_elapsed_and_remaining(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(common.time, "monotonic", clock)
    out = io.StringIO()
    bar = common.Progress(100, out, quiet=False)
    for g in range(0, 101, 10):
        bar({"generation": g, "episodes": 30 * (g + 1), "best_fitness": -20.0 + g / 100, "mean_fitness": -500.0})
        clock.now += 2.0  # 10 generations every 2 s
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("generation 0/100 episodes 30 best -20.0000") and "remaining ?" in lines[0]
    assert lines[1].endswith("elapsed 0:02 remaining 0:18")
    assert lines[-1].startswith("generation 100/100") and lines[-1].endswith("elapsed 0:20 remaining 0:00")


def test_progress_with_an_episode_budget(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(common.time, "monotonic", clock)
    out = io.StringIO()
    bar = common.Progress(1000, out, quiet=False, unit="episodes")
    for episodes in (7, 260, 530, 1000):
        bar({"episodes": episodes, "best_fitness": -15.5})
        clock.now += 60.0
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("episodes 7/1000 best -15.5000")
    assert lines[1] == "episodes 260/1000 best -15.5000 elapsed 1:00 remaining 2:55"
    assert lines[-1].startswith("episodes 1000/1000")


def test_progress_bar_on_a_terminal_and_quiet(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(common.time, "monotonic", clock)

    class Tty(io.StringIO):
        def isatty(self):
            return True

    out = Tty()
    bar = common.Progress(10, out, quiet=False)
    bar({"generation": 0, "episodes": 1, "best_fitness": -1.0})
    clock.now += 5
    bar({"generation": 5, "episodes": 9, "best_fitness": -0.5})
    bar.close()
    text = out.getvalue()
    assert text.startswith("\r[") and "gen 5/10" in text and "elapsed 0:05 remaining 0:05" in text
    assert text.endswith("\n")
    quiet = io.StringIO()
    common.Progress(10, quiet, quiet=True)({"generation": 1, "episodes": 1, "best_fitness": 0.0})
    assert quiet.getvalue() == ""


def test_format_clock():
    assert [common.format_clock(s) for s in (0, 59.4, 61, 3600, 3725)] == ["0:00", "0:59", "1:01", "1:00:00",
                                                                          "1:02:05"]
