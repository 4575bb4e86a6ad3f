"""The whole pipeline on the second world (door): generate, evolve, plan, export - not office-specific."""

import json

from llmgpbt.cli import main

GOOD = "['f(', 'task_done?', 's(', 'go_to_door', 'open_door', 'pass_door', 'close_door', ')', ')']"
WEAK = "['s(', 'go_to_door', 'open_door', ')']"


def recording(tmp_path):
    path = tmp_path / "door.json"
    path.write_text(json.dumps({"world": "door", "scenario": 1, "model": "test",
                                "responses": [GOOD, WEAK, "s( go_to_door opn_door )"]}))
    return str(path)


def test_generate_evolve_plan_export_on_the_door_world(tmp_path, capsys):
    rec = recording(tmp_path)
    assert main(["generate", "--world", "door", "--provider", "replay", "--responses", rec, "-n", "2",
                 "--json", "Get into the room."]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {t["tree"] for t in out["trees"]} <= {"f( task_done? s( go_to_door open_door pass_door close_door ) )",
                                                "s( go_to_door open_door )"}
    assert main(["evolve", "--world", "door", "--method", "paper", "--generations", "40", "--population", "10",
                 "--json", "--quiet"]) == 0
    evolved = json.loads(capsys.readouterr().out)
    assert evolved["episodes"] > 0
    run = tmp_path / "plan"
    assert main(["plan", "--world", "door", "--provider", "replay", "--responses", rec, "--population", "6",
                 "--method", "paper", "--generations", "30", "--out", str(run), "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["completed"] and summary["best_fitness"] > -10
    best = (run / "best.txt").read_text().strip()
    assert main(["export", best, "--world", "door", "--format", "btcpp", "--out", str(tmp_path / "door.xml")]) == 0
    xml = (tmp_path / "door.xml").read_text()
    assert "ReactiveFallback" in xml and "TreeNodesModel" in xml
    assert main(["import", str(tmp_path / "door.xml")]) == 0
    assert capsys.readouterr().out.strip().endswith(best)
