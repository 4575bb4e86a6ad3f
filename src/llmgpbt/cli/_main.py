"""Entry point: one module per subcommand, each with ``add_parser`` and ``run``.

Exit status: 0 success; 1 a command's own "no result" (e.g. ``generate``
accepted no tree, ``worlds --check`` found problems); 2 bad input or a
failure the user can act on (every :class:`LlmgpbtError`, a usage error, an
operating-system error such as a full disk or a denied permission), always
as one ``llmgpbt COMMAND: error: ...`` message and never a traceback; 130
interrupted (Ctrl-C); 70 an internal error (a bug): one line asking for a
report, the traceback only with ``LLMGPBT_DEBUG=1``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback

from .._errors import LlmgpbtError
from ._common import CliParser

__all__ = ["main", "build_parser", "EXIT_USAGE", "EXIT_INTERNAL", "EXIT_INTERRUPTED"]

#: bad input, or a failure the user can act on
EXIT_USAGE = 2
#: a bug in llmgpbt
EXIT_INTERNAL = 70
#: interrupted by the user (128 + SIGINT)
EXIT_INTERRUPTED = 130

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


class _CommandListFormatter(argparse.HelpFormatter):
    """Top-level help: every command and its description on one line."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=24, width=112)

    def add_argument(self, action: argparse.Action) -> None:
        super().add_argument(action)
        if isinstance(action, argparse._SubParsersAction):
            # argparse measures the command names one indent short of where it prints them
            self._action_max_length += 2


def build_parser() -> argparse.ArgumentParser:
    """The ``llmgpbt`` parser with every subcommand."""
    from .. import __version__

    parser = CliParser(
        prog="llmgpbt",
        formatter_class=_CommandListFormatter,
        description="Behaviour trees for robot tasks: LLM candidates refined by genetic programming.",
        epilog="`llmgpbt COMMAND --help` gives the options of a command.  Bad input: exit status 2 "
               "and one message; LLMGPBT_DEBUG=1 shows the traceback of an internal error.",
    )
    parser.add_argument("--version", action="version", version=f"llmgpbt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    for module in _COMMANDS.values():
        mod = importlib.import_module(f".{module}", __package__)
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser


def _parse(parser: argparse.ArgumentParser, argv: list[str] | None) -> tuple[argparse.Namespace | None, int]:
    try:
        return parser.parse_args(argv), 0
    except SystemExit as exc:  # --help, --version, a usage error: already printed
        code = exc.code
        return None, code if isinstance(code, int) else (0 if code is None else EXIT_USAGE)


def _os_error(exc: OSError) -> str:
    what = exc.strerror or str(exc) or type(exc).__name__
    name = f" {exc.filename!r}" if exc.filename else ""
    return f"{what}{':' if name else ''}{name}"


def _internal(command: str, exc: BaseException) -> int:
    if os.environ.get("LLMGPBT_DEBUG"):
        traceback.print_exception(exc, file=sys.stderr)
    print(f"llmgpbt {command}: internal error ({type(exc).__name__}: {exc}); this is a bug, please report it "
          f"with the command line" + ("" if os.environ.get("LLMGPBT_DEBUG") else
                                      " (LLMGPBT_DEBUG=1 shows the traceback)"), file=sys.stderr)
    return EXIT_INTERNAL


def _run(args: argparse.Namespace) -> int:
    command = args.command
    try:
        return int(args._run(args) or 0)
    except LlmgpbtError as exc:
        print(f"llmgpbt {command}: error: {exc}", file=sys.stderr)
    except KeyboardInterrupt:
        print(f"llmgpbt {command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # disk full, permission denied, file too large ...
        print(f"llmgpbt {command}: error: {_os_error(exc)}", file=sys.stderr)
    except ValueError as exc:
        if "embedded null byte" not in str(exc):
            return _internal(command, exc)
        # the operating system's refusal of a file name, raised by Python as ValueError, not OSError
        print(f"llmgpbt {command}: error: a file name holds a NUL byte", file=sys.stderr)
    except MemoryError:
        print(f"llmgpbt {command}: error: out of memory (is an input far larger than expected?)", file=sys.stderr)
    except Exception as exc:  # noqa: BLE001 - the last line of defence against a traceback
        return _internal(command, exc)
    return EXIT_USAGE


def main(argv: list[str] | None = None) -> int:
    """Run ``llmgpbt`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = build_parser()
    args, code = _parse(parser, argv)
    if args is None:
        return code
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    return _run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
