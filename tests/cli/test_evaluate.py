"""``llmgpbt evaluate``: JSON rows, the cost table, bad trees reported without stopping the others."""

import json

from llmgpbt.cli import main

S1 = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"


def test_json_row_fields(capsys):
    assert main(["evaluate", "--json", "--episodes", "2", S1]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["tree"] == S1 and row["episodes"] == 2 and row["completed_rate"] == 1.0
    assert -15.1 < row["fitness_mean"] < -14.9 and row["fitness_std"] >= 0
    assert set(row["costs"]) >= {"nodes", "cube_goal_dist", "loc_error", "robot_cube_dist", "elapsed"}


def test_table_shows_cost_terms(capsys):
    assert main(["evaluate", "--scenario", "2", S1]) == 0
    out = capsys.readouterr().out
    assert "incomplete" in out and "total cost" in out and "elapsed" in out


def test_trees_file_keeps_going_past_bad_lines(tmp_path, capsys):
    f = tmp_path / "trees.txt"
    f.write_text("# a comment\n" + S1 + "\n['s(', 'localise', 'upp', ')']\n\ns( localise up )\n")
    assert main(["evaluate", "--json", "--trees", str(f)]) == 2
    captured = capsys.readouterr()
    rows = [json.loads(line) for line in captured.out.splitlines()]
    assert [r.get("line") for r in rows] == [None, 3, None]
    assert rows[1]["problems"][0]["index"] == 2 and "did you mean `up`" in rows[1]["error"]
    assert "line 3:" in captured.err
    assert rows[2]["tree"] == "s( localise up )"


def test_same_seed_same_numbers_and_clear_errors(capsys):
    main(["evaluate", "--json", "--profile", "stochastic-3", "--episodes", "5", "--seed", "4", S1])
    main(["evaluate", "--json", "--profile", "stochastic-3", "--episodes", "5", "--seed", "4", S1])
    a, b = capsys.readouterr().out.splitlines()
    assert a == b
    assert main(["evaluate", "--profile", "stochastic9", S1]) == 2
    assert "did you mean `stochastic-3`" in capsys.readouterr().err
    assert main(["evaluate", "--trees", "/nonexistent/file"]) == 2
    assert "cannot read trees file" in capsys.readouterr().err


# -- tree inputs and seeding (issue 12: BOM, empty file, huge input; one seeding rule) -------------------------


def test_trees_file_with_a_utf8_bom(tmp_path, capsys):
    f = tmp_path / "bom.txt"
    f.write_bytes(b"\xef\xbb\xbf" + S1.encode() + b"\n")
    assert main(["evaluate", "--json", "--trees", str(f)]) == 0
    assert json.loads(capsys.readouterr().out)["tree"] == S1


def test_empty_trees_file_is_an_error(tmp_path, capsys):
    for text in ("", "\n\n", "# only a comment\n"):
        f = tmp_path / "empty.txt"
        f.write_text(text)
        assert main(["evaluate", "--trees", str(f)]) == 2
        captured = capsys.readouterr()
        assert "holds no tree" in captured.err and captured.out == ""


def test_same_tree_same_figure_wherever_it_is(tmp_path, capsys):
    """The figure is a pure function of (tree, seed, episodes): not of the tree's line in the file."""
    from llmgpbt.bt import tokenize
    from llmgpbt.pipeline import evaluate_seeded
    from llmgpbt.world import make_world

    f = tmp_path / "trees.txt"
    f.write_text("s( localise up )\n" + S1 + "\n" + S1 + "\n")
    argv = ["--json", "--profile", "stochastic-2", "--episodes", "4", "--seed", "9"]
    assert main(["evaluate", *argv, "--trees", str(f)]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert main(["evaluate", *argv, S1]) == 0
    single = json.loads(capsys.readouterr().out)
    assert rows[1] == rows[2] == single
    world = make_world("office", profile="stochastic-2")
    assert evaluate_seeded(world, tokenize(S1), seed=9, episodes=4).fitness == single["fitness_mean"]


def test_hostile_trees_files_fail_fast(tmp_path, capsys):
    import time

    big = tmp_path / "big.txt"
    big.write_text(S1 + "\n" + "s( " + "localise " * 120_000 + ")\n")  # a line of about 1 MB
    deep = tmp_path / "deep.txt"
    deep.write_text(S1 + "\n" + "s( f( " * 600 + "localise" + " )" * 1200 + "\n" + S1 + "\n")
    for path, code, message in (("/dev/zero", 2, "limit"), (str(big), 2, "limit"), (str(deep), 2, "line 2")):
        start = time.monotonic()
        assert main(["evaluate", "--json", "--trees", path]) == code
        assert time.monotonic() - start < 20
        captured = capsys.readouterr()
        assert message in captured.err and "Traceback" not in captured.err
        assert len(captured.err) < 20_000, "a hostile line must not print a wall of problems"
    # the deep line is reported, and the lines around it are still evaluated
    rows = [json.loads(line) for line in captured.out.splitlines()]
    assert [r.get("line") for r in rows] == [None, 2, None] and rows[0]["tree"] == S1
