"""``llmgpbt export TREE --format ...``: a tree for BehaviorTree.CPP, py_trees, tools and pictures."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .._errors import ConfigError
from .._io import atomic_write
from ._common import add_out_option, add_world_options, read_tree_spec, world_from_args

FORMATS = ("btcpp", "pytrees", "json", "dot", "png", "svg")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("export", help="write a tree as BT.CPP XML, py_trees code, JSON, DOT, PNG or SVG",
                              description="TREE is a file or a tree text, e.g. \"f( task_done? s( a b ) )\".  "
                                          "With --world the tree's skills are checked against the world's.")
    p.add_argument("tree", metavar="TREE")
    p.add_argument("--format", "-f", choices=FORMATS, default="btcpp")
    add_out_option(p, "file", flags=("--out", "-O"), help="output file (default: standard output)")
    p.add_argument("--explicit", action="store_true", help="btcpp: <Action ID=...> leaves instead of <skill/>")
    add_world_options(p, default=None)
    return p


def _render(node: Any, fmt: str, cat: Any, explicit: bool) -> "str | bytes":
    from .. import export

    if fmt == "btcpp":
        return export.to_btcpp_xml(node, cat, explicit=explicit)
    writers = {"pytrees": export.to_pytrees_source, "json": export.to_json, "dot": export.to_dot,
               "svg": export.render_tree_svg, "png": export.render_tree_png}
    return writers[fmt](node)


def run(args: argparse.Namespace) -> int:
    world = world_from_args(args)
    cat = world.catalogue if world is not None else None
    node = read_tree_spec(args.tree, cat)
    data = _render(node, args.format, cat, args.explicit)
    if args.out:
        atomic_write(args.out, data)
    elif isinstance(data, bytes):
        if sys.stdout.isatty():
            raise ConfigError("PNG output is binary: use --out FILE")
        sys.stdout.buffer.write(data)
    else:
        sys.stdout.write(data)
    return 0
