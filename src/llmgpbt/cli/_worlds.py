"""``llmgpbt worlds``: the registered and installed worlds (and shared world options)."""

from __future__ import annotations

import argparse
from typing import Any

from .._errors import ConfigError


def add_world_args(p: argparse.ArgumentParser, *, required: bool = False, default: str | None = None) -> None:
    p.add_argument("--world", "-w", required=required, default=default,
                   help="world name, plugin name or module:Class" + (f" (default: {default})" if default else ""))
    p.add_argument("--scenario", "-s", type=int, default=None, help="the world's scenario (office: 1-3, door: 1-2)")
    p.add_argument("--option", "-o", action="append", default=[], metavar="KEY=VALUE",
                   help="another world option, e.g. -o profile=stochastic-1 (repeatable)")


def world_from_args(args: argparse.Namespace) -> Any:
    from ..world import make_world

    if not getattr(args, "world", None):
        return None
    options: dict[str, Any] = {}
    if args.scenario is not None:
        options["scenario"] = args.scenario
    for item in args.option:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--option {item!r}: expected KEY=VALUE")
        options[key.strip()] = value
    return make_world(args.world, **options)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("worlds", help="list the worlds trees can be evaluated in",
                              description="List registered worlds, installed plugins (entry point group "
                                          "llmgpbt.worlds) and, with --check, run the conformance checker.")
    p.add_argument("--check", action="store_true", help="run check_world on every world (default options)")
    return p


def run(args: argparse.Namespace) -> int:
    from ..world import make_world
    from ..world._registry import check_world, world_names, world_summary

    bad = 0
    for name in world_names():
        line = f"{name:12s} {world_summary(name)}"
        if args.check:
            problems = check_world(make_world(name), raise_on_error=False)
            line += "  [ok]" if not problems else f"  [{len(problems)} problem(s)]"
            bad += bool(problems)
            print(line)
            for pr in problems:
                print(f"    - {pr}")
        else:
            print(line)
    return 1 if bad else 0
