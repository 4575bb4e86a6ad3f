"""Entry point: one module per subcommand, each with ``add_parser`` and ``run``."""

from __future__ import annotations

import argparse
import importlib
import sys

from .._errors import LlmgpbtError

# subcommand -> module; a module provides add_parser(subparsers) and run(args) -> int
_COMMANDS = {
    "plan": "_plan",
    "generate": "_generate",
    "evolve": "_evolve",
    "evaluate": "_evaluate",
    "experiment": "_experiment",
    "export": "_export",
    "import": "_import",
    "worlds": "_worlds",
    "skills": "_skills",
    "render-world": "_render_world",
}


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="llmgpbt",
        description="Behaviour trees for robot tasks: LLM candidates refined by genetic programming.",
    )
    parser.add_argument("--version", action="version", version=f"llmgpbt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in _COMMANDS.items():
        try:
            mod = importlib.import_module(f".{module}", __package__)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.endswith(module):
                continue  # command not built yet
            raise
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except LlmgpbtError as exc:
        print(f"llmgpbt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"llmgpbt {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
