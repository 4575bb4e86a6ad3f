"""Pictures, JSON and DOT."""

import pytest

from llmgpbt.bt import parse
from llmgpbt.export import from_json, render_tree_png, render_tree_svg, render_world_png, to_dot, to_json
from llmgpbt.world import make_world

TREE = "f( task_done? s( localise p2( up tuck ) move_pick0 ) )"


def test_svg_shapes():
    svg = render_tree_svg(TREE)
    assert svg.startswith("<svg") and svg.count('class="condition"') == 1 and svg.count('class="action"') == 4
    assert svg.count('class="control"') == 3 and "→" in svg and "?" in svg and "⇉2" in svg


def test_png_bytes():
    assert render_tree_png(TREE)[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", ["office", "door"])
def test_world_pictures(name):
    assert render_world_png(make_world(name, scenario=2))[:4] == b"\x89PNG"


def test_generic_world_picture():
    class W:
        name = "x"
        catalogue = make_world("door").catalogue
    assert render_world_png(W())[:4] == b"\x89PNG"


def test_json_round_trip_and_dot():
    node = parse(TREE)
    assert from_json(to_json(node)) == node
    dot = to_dot(node)
    assert dot.startswith("digraph") and "shape=ellipse" in dot


def test_json_errors():
    with pytest.raises(Exception, match="unknown node type"):
        from_json('{"type": "seq", "children": []}')
