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
