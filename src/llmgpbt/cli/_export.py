"""``llmgpbt export TREE --format ...``: a tree for BehaviorTree.CPP, py_trees, tools and pictures."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .._errors import ConfigError
from ._worlds import add_world_args, world_from_args

FORMATS = ("btcpp", "pytrees", "json", "dot", "png", "svg")


def read_tree(spec: str, catalogue: Any = None):
    """TREE is a file (tree text in any form, BT.CPP .xml, .json) or the tree text itself."""
    from ..bt import parse
    from ..export import from_btcpp_xml, from_json

    p = Path(spec)
    text = spec
    if len(spec) < 4096 and "(" not in spec and "[" not in spec:
        try:
            text = p.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigError(f"tree {spec!r}: no such file, and not a tree text") from None
        except OSError as exc:
            raise ConfigError(f"cannot read {spec}: {exc.strerror or exc}") from None
    stripped = text.lstrip()
    if stripped.startswith("<"):
        return from_btcpp_xml(text, catalogue=catalogue)
    if stripped.startswith("{"):
        return from_json(text)
    return parse(text, catalogue.names if catalogue is not None else None)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("export", help="write a tree as BT.CPP XML, py_trees code, JSON, DOT, PNG or SVG",
                              description="TREE is a file or a tree text, e.g. \"f( task_done? s( a b ) )\".")
    p.add_argument("tree", metavar="TREE")
    p.add_argument("--format", "-f", choices=FORMATS, default="btcpp")
    p.add_argument("--out", "-O", default=None, help="output file (default: standard output)")
    p.add_argument("--explicit", action="store_true", help="btcpp: <Action ID=...> leaves instead of <skill/>")
    add_world_args(p)
    return p


def run(args: argparse.Namespace) -> int:
    from .. import export

    world = world_from_args(args)
    cat = world.catalogue if world is not None else None
    node = read_tree(args.tree, cat)
    fmt = args.format
    data: str | bytes
    if fmt == "btcpp":
        data = export.to_btcpp_xml(node, cat, explicit=args.explicit)
    elif fmt == "pytrees":
        data = export.to_pytrees_source(node)
    elif fmt == "json":
        data = export.to_json(node)
    elif fmt == "dot":
        data = export.to_dot(node)
    elif fmt == "svg":
        data = export.render_tree_svg(node)
    else:
        data = export.render_tree_png(node)
    if args.out:
        try:
            Path(args.out).write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))
        except OSError as exc:
            raise ConfigError(f"cannot write {args.out}: {exc.strerror or exc}") from None
    elif isinstance(data, bytes):
        if sys.stdout.isatty():
            raise ConfigError("PNG output is binary: use --out FILE")
        sys.stdout.buffer.write(data)
    else:
        sys.stdout.write(data)
    return 0
