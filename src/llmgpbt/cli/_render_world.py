"""``llmgpbt render-world``: a top-view PNG of a world (the environment image of the LLM prompt)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .._errors import ConfigError
from ._worlds import add_world_args, world_from_args


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("render-world", help="draw a world's top view as PNG")
    add_world_args(p, default="office")
    p.add_argument("--out", default=None, help="output file (default: <world>-top-view.png)")
    return p


def run(args: argparse.Namespace) -> int:
    from ..export import render_world_png

    world = world_from_args(args)
    out = Path(args.out or f"{world.name}-top-view.png")
    try:
        out.write_bytes(render_world_png(world))
    except OSError as exc:
        raise ConfigError(f"cannot write {out}: {exc.strerror or exc}") from None
    print(out)
    return 0
