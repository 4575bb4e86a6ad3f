"""CLI: export, import, worlds, skills, render-world."""

from llmgpbt.cli import main

TREE = "f( task_done? s( go_to_door open_door pass_door close_door ) )"


def test_export_import_round_trip(tmp_path, capsys):
    out = tmp_path / "t.xml"
    assert main(["export", TREE, "--format", "btcpp", "--out", str(out), "--world", "door"]) == 0
    assert main(["import", str(out), "--world", "door"]) == 0
    assert capsys.readouterr().out.strip() == TREE


def test_other_formats(tmp_path):
    for fmt in ("pytrees", "json", "dot", "png", "svg"):
        out = tmp_path / f"t.{fmt}"
        assert main(["export", TREE, "-f", fmt, "-O", str(out)]) == 0
        assert out.stat().st_size > 50


def test_user_errors_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.xml"
    bad.write_text("<root><BehaviorTree><Sequense><a/></Sequense></BehaviorTree></root>")
    assert main(["import", str(bad)]) == 2
    assert "line 1" in capsys.readouterr().err
    assert main(["skills", "--world", "dor"]) == 2
    assert "did you mean `door`" in capsys.readouterr().err


def test_worlds_skills_render(tmp_path, capsys):
    assert main(["worlds", "--check"]) == 0
    out = capsys.readouterr().out
    assert "office" in out and "door" in out
    assert main(["skills", "--world", "door", "--scenario", "2", "--format", "yaml"]) == 0
    assert "unlock_door" in capsys.readouterr().out
    png = tmp_path / "w.png"
    assert main(["render-world", "--world", "door", "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
