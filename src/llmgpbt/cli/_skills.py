"""``llmgpbt skills``: a world's skill catalogue (text, YAML or JSON); the office world by default."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ._common import add_world_options, world_from_args


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("skills", help="show a world's skills", description=(
        "Print a world's skill catalogue; --format yaml gives a template for your own world's catalogue."))
    add_world_options(p)
    p.add_argument("--format", "-f", choices=("text", "yaml", "json"), default="text")
    p.add_argument("--facts", action="store_true", help="text format: also print the facts of the detailed prompt")
    return p


def _text(cat: Any, facts: bool) -> None:
    width = max(len(s.name) for s in cat)
    for s in cat:
        print(f"{s.kind:9s} {s.name:{width}s}  {s.description}")
        if facts:
            for f in s.facts:
                print(f"{'':{width + 12}s}- {f}")
    if facts and cat.facts:
        print("\nworld facts:")
        for f in cat.facts:
            print(f"  - {f}")


def run(args: argparse.Namespace) -> int:
    cat = world_from_args(args).catalogue
    if args.format == "json":
        print(json.dumps(cat.to_dict(), indent=2))
    elif args.format == "yaml":
        from ..world import catalogue_to_yaml

        print(catalogue_to_yaml(cat), end="")
    else:
        _text(cat, args.facts)
    return 0
