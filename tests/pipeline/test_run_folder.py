"""The plan run folder writer: every file written whole, one writer at a time, settings compared on resume."""

import json

import pytest

from llmgpbt import ConfigError
from llmgpbt.pipeline import OUTPUTS, RunFolder, setting_differences
from llmgpbt.world import make_world

SETTINGS = {"task": "t", "world": "office", "world_options": {"scenario": 1},
            "config": {"seed": 0, "method": "refine", "workers": 1}}
TREE = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )".split()


def test_only_settings_that_change_a_result_are_compared():
    changed = json.loads(json.dumps(SETTINGS))
    changed["config"]["workers"] = 2
    assert setting_differences(SETTINGS, changed) == []
    changed["config"]["seed"] = 3
    changed["world_options"]["scenario"] = 2
    assert setting_differences(SETTINGS, changed) == ["config.seed: 0 in the run, 3 now",
                                                      "world_options.scenario: 1 in the run, 2 now"]


def test_the_folder_is_written_whole_and_locked_while_open(tmp_path):
    folder = RunFolder(tmp_path / "run")
    folder.open(SETTINGS)
    try:
        with pytest.raises(ConfigError, match="in use by another plan run"):
            RunFolder(tmp_path / "run", force=True).open(SETTINGS)
        folder.write_curve([(0, -20.0), (10, -15.5)], marker=3, title="t")
        folder.write_initial([TREE], ["llm"], [-15.0])
        folder.write_best(TREE, make_world("office").catalogue)
        folder.write_summary({"best_fitness": -15.0})
    finally:
        folder.close()
    names = {p.name for p in (tmp_path / "run").iterdir()}
    assert {"settings.json", "curve.csv", "curve.png", "best.txt", "best.xml", "summary.json"} <= names
    assert not [n for n in names if n.endswith(".tmp")]
    assert (tmp_path / "run" / "curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "run" / "curve.csv").read_text().splitlines()[0] == "generation,episodes,best_fitness"
    # closed: the next writer may take it (and must say --force to overwrite the run)
    with pytest.raises(ConfigError, match="holds a run"):
        RunFolder(tmp_path / "run").open(SETTINGS)
    again = RunFolder(tmp_path / "run", force=True)
    again.open(SETTINGS)
    again.close()
    left = {p.name for p in (tmp_path / "run").iterdir()}
    assert not left & set(OUTPUTS)  # nothing of the old run is mistaken for the new one's


def test_resume_compares_and_keeps_the_start_time(tmp_path):
    first = RunFolder(tmp_path / "run")
    first.open(SETTINGS)
    first.close()
    started = json.loads((tmp_path / "run" / "settings.json").read_text())["started"]
    other = json.loads(json.dumps(SETTINGS))
    other["task"] = "u"
    with pytest.raises(ConfigError, match="task: t in the run, u now"):
        RunFolder(tmp_path / "run", resume=True).open(other)
    same = RunFolder(tmp_path / "run", resume=True)
    same.open(SETTINGS)
    same.close()
    assert json.loads((tmp_path / "run" / "settings.json").read_text())["started"] == started


def test_a_folder_of_something_else_is_refused(tmp_path):
    (tmp_path / "settings.json").write_text(json.dumps({"params": {}, "seed": 0}))
    with pytest.raises(ConfigError, match="something else than a plan run"):
        RunFolder(tmp_path, resume=True).open(SETTINGS)
