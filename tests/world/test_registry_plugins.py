"""Registry: built-ins, module:Class strings, did-you-mean; YAML catalogues."""

import pytest

from llmgpbt import ConfigError, UnknownNameError
from llmgpbt.world import make_world, world_names
from llmgpbt.world._yaml import catalogue_from_yaml, load_catalogue


def test_builtin_worlds():
    assert {"office", "door"} <= set(world_names())


def test_module_class_string():
    w = make_world("llmgpbt.world.door:DoorWorld", scenario=2)
    assert w.name == "door" and "fetch_key" in w.catalogue


def test_unknown_names():
    with pytest.raises(UnknownNameError, match="did you mean `door`"):
        make_world("dor")
    with pytest.raises(ConfigError, match="has no attribute"):
        make_world("llmgpbt.world.door:Nope")
    with pytest.raises(ConfigError, match="cannot import"):
        make_world("no_such_module_xyz:World")


def test_yaml_catalogue(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("facts: [A fact.]\nskills:\n  - {name: go, kind: action, description: go., facts: Must be awake.}\n"
                 "  - {name: 'ok?', kind: condition, description: fine.}\n")
    cat = load_catalogue(p)
    assert cat.names == ("go", "ok?") and cat["go"].facts == ("Must be awake.",) and cat.facts == ("A fact.",)


@pytest.mark.parametrize("text, match", [
    ("skills: [", "not valid YAML"),
    ("skils: []", "a 'skills' list"),
    ("skills:\n  - {name: go, kind: action, descripton: x}", "did you mean `description`"),
    ("skills:\n  - {name: go, kind: action}", "has no description"),
    ("skills:\n  - {name: 'go?', kind: action, description: x}", "condition names end with"),
    ("skills:\n  - {name: go, kind: verb, description: x}", "kind must be"),
])
def test_yaml_errors(text, match):
    with pytest.raises(ConfigError, match=match):
        catalogue_from_yaml(text, "c.yaml")


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_catalogue(tmp_path / "nope.yaml")


def test_a_factory_must_make_a_world():
    from llmgpbt.world import register_world

    class NotAWorld:
        name = "duck"

    register_world("duck-test", NotAWorld)
    try:
        with pytest.raises(ConfigError, match="without catalogue, options, run_episode.*subclass llmgpbt.world.World"):
            make_world("duck-test")
    finally:
        from llmgpbt.world._registry import _FACTORIES

        _FACTORIES.pop("duck-test")


def test_relative_catalogue_paths(tmp_path, monkeypatch):
    (tmp_path / "c.yaml").write_text("skills:\n  - {name: go, kind: action, description: go.}\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert load_catalogue("c.yaml", base=tmp_path).names == ("go",)  # a folder
    assert load_catalogue("c.yaml", base=tmp_path / "module.py").names == ("go",)  # a file: its folder
    module = tmp_path / "mod.py"
    module.write_text("from llmgpbt.world import load_catalogue\nCAT = load_catalogue('c.yaml')\n")
    namespace = {"__file__": str(module)}
    exec(compile(module.read_text(), str(module), "exec"), namespace)  # as a module file would run it
    assert namespace["CAT"].names == ("go",)
    with pytest.raises(ConfigError, match="cannot read"):
        load_catalogue("c.yaml")  # this test module's folder has no c.yaml
