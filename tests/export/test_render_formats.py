"""Pictures, JSON and DOT."""

import io

import numpy as np
import pytest

from llmgpbt import ConfigError
from llmgpbt.bt import parse
from llmgpbt.export import from_json, render_tree_png, render_tree_svg, render_world_png, to_dot, to_json
from llmgpbt.world import make_world

TREE = "f( task_done? s( localise p2( up tuck ) move_pick0 ) )"


def test_svg_shapes():
    svg = render_tree_svg(TREE)
    assert svg.startswith("<svg") and svg.count('class="condition"') == 1 and svg.count('class="action"') == 4
    assert svg.count('class="control"') == 3 and "→" in svg and "?" in svg and "⇉2" in svg


def decoded(png: bytes) -> np.ndarray:
    """The PNG's pixels (height, width, channels), after checking it is a real, non-blank picture."""
    import matplotlib.image

    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = matplotlib.image.imread(io.BytesIO(png), format="png")
    assert pixels.ndim == 3 and pixels.shape[2] in (3, 4)
    rgb = pixels[..., :3]
    assert float(rgb.std()) > 0.01  # not one flat colour
    assert float((rgb < 0.5).mean()) > 0.001  # some dark ink (text, lines) on the background
    return pixels


def test_png_bytes():
    pixels = decoded(render_tree_png(TREE))
    height, width = pixels.shape[:2]
    assert width > height > 50  # 8 leaves side by side, 3 levels
    bigger = decoded(render_tree_png("s( " + " ".join(["localise"] * 12) + " )"))
    assert bigger.shape[1] > width


@pytest.mark.parametrize("name, size", [("office", (800, 600)), ("door", (320, 700))])
def test_world_pictures(name, size):
    pixels = decoded(render_world_png(make_world(name, scenario=2)))
    assert pixels.shape[:2] == size


def test_generic_world_picture():
    from llmgpbt.world import World

    class W(World):
        name = "x"
        catalogue = make_world("door").catalogue
        options = {}

        def run_episode(self, tokens, rng):
            raise NotImplementedError

        def default_weights(self):
            return {"nodes": 1.0, "terms": {}}

    pixels = decoded(render_world_png(W()))
    assert pixels.shape[1] == 600 and pixels.shape[0] >= 250  # one line per skill


def test_world_picture_must_be_png():
    from llmgpbt import ConfigError

    class Bad:
        name = "bad"

        def render_top_view(self):
            return "a picture"

    with pytest.raises(ConfigError, match="must return PNG bytes"):
        render_world_png(Bad())


def test_json_round_trip_and_dot():
    node = parse(TREE)
    assert from_json(to_json(node)) == node
    dot = to_dot(node)
    assert dot.startswith("digraph") and "shape=ellipse" in dot


def test_json_errors():
    with pytest.raises(ConfigError, match="unknown node type"):
        from_json('{"type": "seq", "children": []}')
