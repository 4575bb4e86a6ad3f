"""Options and helpers shared by several subcommands."""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from .._errors import ConfigError

__all__ = ["Progress", "add_world_options", "world_from_args", "print_json", "read_tree_lines"]


def add_world_options(p: argparse.ArgumentParser, *, profile: bool = True) -> None:
    g = p.add_argument_group("world")
    g.add_argument("--world", default="office", help="world name, plugin name or module:Factory (default: office)")
    g.add_argument("--scenario", type=int, default=None, help="office scenario 1, 2 or 3 (default: 1)")
    if profile:
        g.add_argument("--profile", default=None,
                       help="failure profile: deterministic, stochastic-1/2/3 or custom:p_drop=0.1,... (default: deterministic)")
    g.add_argument("--skills", default=None, help="office skill set: minimal, noise7, noise14, safe, all (default: minimal)")
    g.add_argument("--world-option", action="append", default=[], metavar="KEY=VALUE",
                   help="extra option passed to the world factory (repeatable)")


def _value(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text


def world_options(args: argparse.Namespace) -> dict[str, Any]:
    opts: dict[str, Any] = {}
    for name in ("scenario", "profile", "skills"):
        v = getattr(args, name, None)
        if v is not None:
            opts[name] = v
    for item in getattr(args, "world_option", []) or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--world-option {item!r}: expected KEY=VALUE")
        opts[key] = _value(value)
    return opts


def world_from_args(args: argparse.Namespace):
    from ..world import make_world

    return make_world(args.world, **world_options(args))


def print_json(obj: Any) -> None:
    sys.stdout.write(json.dumps(obj, allow_nan=False, default=str) + "\n")
    sys.stdout.flush()


def read_tree_lines(path: str) -> list[tuple[int, str]]:
    """(line number, text) of every tree in a file: one per line, '#' comments and blanks skipped."""
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except OSError as exc:
        raise ConfigError(f"cannot read trees file {path!r}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"trees file {path!r} is not UTF-8 text") from None
    out = [(i + 1, line.strip()) for i, line in enumerate(lines)]
    return [(n, t) for n, t in out if t and not t.startswith("#")]


class Progress:
    """A one-line bar on a terminal, plain lines otherwise."""

    def __init__(self, generations: int, stream: Any, quiet: bool) -> None:
        self.total = max(1, generations)
        self.stream = stream
        self.quiet = quiet
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.every = max(1, generations // 20)
        self.last = 0.0
        self.drawn = False

    def __call__(self, rec: dict) -> None:
        if self.quiet:
            return
        g = rec["generation"]
        if self.tty:
            now = time.monotonic()
            if now - self.last < 0.1 and g < self.total:
                return
            self.last = now
            width = 30
            filled = int(width * min(g, self.total) / self.total)
            bar = "#" * filled + "-" * (width - filled)
            self.stream.write(f"\r[{bar}] gen {g}/{self.total}  episodes {rec['episodes']}  "
                              f"best {rec['best_fitness']:.3f} ")
            self.stream.flush()
            self.drawn = True
        elif g % self.every == 0 or g == self.total:
            self.stream.write(f"generation {g}/{self.total} episodes {rec['episodes']} "
                              f"best {rec['best_fitness']:.4f} mean {rec['mean_fitness']:.2f} "
                              f"seconds {rec['seconds']:.1f}\n")
            self.stream.flush()

    def close(self) -> None:
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
