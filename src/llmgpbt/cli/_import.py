"""``llmgpbt import FILE.xml``: read a BehaviorTree.CPP v4 tree back into llmgpbt's forms."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import add_world_options, input_path, world_from_args


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("import", help="read a BehaviorTree.CPP v4 XML tree",
                              description="Parse a BT.CPP v4 XML file safely and print the tree.  With --world "
                                          "the tree's skills are checked against the world's.")
    p.add_argument("file", metavar="FILE.xml", type=input_path)
    p.add_argument("--format", "-f", choices=("compact", "tokens", "functional", "json"), default="compact")
    p.add_argument("--tree-id", default=None, help="the <BehaviorTree ID> to read (default: main_tree_to_execute)")
    add_world_options(p, default=None)
    return p


def run(args: argparse.Namespace) -> int:
    from ..bt import check_tokens, read_tree_text, to_compact, to_functional, to_tokens
    from ..export import from_btcpp_xml, to_json

    data = read_tree_text(args.file, what="BT.CPP XML file")
    world = world_from_args(args)
    cat = world.catalogue if world is not None else None
    node = from_btcpp_xml(data, tree_id=args.tree_id, catalogue=cat)
    if cat is not None:
        check_tokens(to_tokens(node), cat)
    if args.format == "tokens":
        print(list(to_tokens(node)))
    elif args.format == "functional":
        print(to_functional(node))
    elif args.format == "json":
        print(to_json(node), end="")
    else:
        print(to_compact(node))
    return 0
