"""``llmgpbt render-world``: a top-view PNG of a world (the environment image of the LLM prompt)."""

from __future__ import annotations

import argparse
from typing import Any

from .._io import atomic_write
from ._common import add_out_option, add_world_options, check_out_path, world_from_args


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("render-world", help="draw a world's top view as PNG")
    add_world_options(p)
    add_out_option(p, "file", help="output file (default: <world>-top-view.png)")
    return p


def run(args: argparse.Namespace) -> int:
    from ..export import render_world_png

    world = world_from_args(args)
    out = args.out or check_out_path(f"{world.name}-top-view.png", "file")
    atomic_write(out, render_world_png(world))
    print(out)
    return 0
