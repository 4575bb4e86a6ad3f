"""The option layer every subcommand shares: world options, tree inputs, output paths, numbers, progress.

Each command-line rule is written here once (see "Command-line option
rules" in docs/reliability.md): a command adds its options with the
``add_*`` helpers and reads them back with the matching function, so the
same flag has the same spelling, default and limits in every command.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Sequence

from .._errors import ConfigError

__all__ = [
    "DEFAULT_WORLD", "SEED_LIMIT", "MAX_INITIAL_NODES", "MAX_EPISODES", "MAX_POPULATION", "MAX_GENERATIONS",
    "MAX_WORKERS", "MAX_BATCH",
    "CliParser", "Progress",
    "add_world_options", "world_options", "world_from_args",
    "add_tree_inputs", "tree_inputs", "read_tree_spec", "input_path",
    "add_out_option", "check_out_path",
    "bounded_int", "positive_int", "nonneg_int", "seed_int", "episodes_int", "population_int",
    "generations_int", "workers_int", "bounded_float", "finite_float", "positive_float", "fraction",
    "print_json", "format_clock",
]

#: the world of every command that needs one and is given no --world
DEFAULT_WORLD = "office"
#: seeds are 0 <= seed < 2**63 (numpy and the GP's seed derivation take any such integer)
SEED_LIMIT = 2**63
#: nodes of a random initial tree of the GP: bigger trees cannot be drawn in bounded time
MAX_INITIAL_NODES = 200
#: episodes per tree (evaluation, filter, GP)
MAX_EPISODES = 100_000
#: GP population
MAX_POPULATION = 100_000
#: GP generations
MAX_GENERATIONS = 10_000_000
#: worker processes
MAX_WORKERS = 1024
#: LLM answers per request batch
MAX_BATCH = 1000


# -- the parser: one-line usage errors --------------------------------------------------------------------------


class CliParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line: ``llmgpbt CMD: error: --seed must be ...``.

    The full usage is one ``--help`` away; a wall of usage text hides the line
    that says what is wrong.
    """

    def error(self, message: str) -> None:  # type: ignore[override]
        # argparse says "argument --seed: must be ..."; the option types below word their
        # messages to follow the flag directly ("--seed must be ...")
        if message.startswith("argument "):
            flag, _, rest = message[len("argument "):].partition(": ")
            if rest.startswith("must "):
                message = f"{flag} {rest}"
            elif rest.startswith(tuple(f"{name}{end}" for name in flag.split("/") for end in " :")):
                message = rest  # the message names the flag itself
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# -- numbers ------------------------------------------------------------------------------------------------------


def _int(text: str, what: str) -> int:
    try:
        return int(str(text).strip(), 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be {what}, not {text!r}") from None


def bounded_int(low: int, high: int | None = None, *, name: str | None = None) -> Callable[[str], int]:
    """An argparse ``type``: an integer with ``low <= value`` (and ``value <= high`` when given)."""
    shown = "2**63 - 1" if high == SEED_LIMIT - 1 else str(high)
    what = f"from {low} to {shown}" if high is not None else f"at least {low}"

    def parse(text: str) -> int:
        value = _int(text, "an integer")
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be {what}, not {value}")
        return value

    parse.__name__ = name or f"int[{low},{high if high is not None else ''}]"
    return parse


#: an integer >= 1
positive_int = bounded_int(1, name="positive_int")
#: an integer >= 0
nonneg_int = bounded_int(0, name="nonneg_int")
#: 0 <= seed < 2**63
seed_int = bounded_int(0, SEED_LIMIT - 1, name="seed")
#: episodes per tree: 1 .. MAX_EPISODES
episodes_int = bounded_int(1, MAX_EPISODES, name="episodes")
#: GP population: 2 .. MAX_POPULATION (tournaments need two trees)
population_int = bounded_int(2, MAX_POPULATION, name="population")
#: GP generations: 1 .. MAX_GENERATIONS
generations_int = bounded_int(1, MAX_GENERATIONS, name="generations")
#: worker processes: 1 .. MAX_WORKERS
workers_int = bounded_int(1, MAX_WORKERS, name="workers")


def _float(text: str, what: str) -> float:
    import math

    try:
        value = float(str(text).strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be {what}, not {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be {what}, not {text!r}")
    return value


def bounded_float(low: float | None = None, high: float | None = None, *, low_open: bool = False,
                  name: str | None = None) -> Callable[[str], float]:
    """An argparse ``type``: a finite number within ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    if low is not None and high is not None:
        what = f"a number from {low:g} to {high:g}" + (f" (not {low:g})" if low_open else "")
    elif low is not None:
        what = f"a number {'>' if low_open else '>='} {low:g}"
    elif high is not None:
        what = f"a number <= {high:g}"
    else:
        what = "a finite number"

    def parse(text: str) -> float:
        value = _float(text, what)
        if low is not None and (value < low or (low_open and value == low)):
            raise argparse.ArgumentTypeError(f"must be {what}, not {text!r}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"must be {what}, not {text!r}")
        return value

    parse.__name__ = name or "float"
    return parse


#: any finite number (no nan, no inf)
finite_float = bounded_float(name="finite_float")
#: a finite number > 0
positive_float = bounded_float(0.0, low_open=True, name="positive_float")
#: a number from 0 to 1
fraction = bounded_float(0.0, 1.0, name="fraction")


# -- world options ------------------------------------------------------------------------------------------------


def add_world_options(p: argparse.ArgumentParser, *, default: str | None = DEFAULT_WORLD,
                      profile: bool = True) -> argparse._ArgumentGroup:
    """``--world/-w``, ``--scenario/-s``, ``--profile``, ``--skills`` and ``--world-option/-o KEY=VALUE``.

    ``default=None`` makes the world optional (``world_from_args`` then
    gives None without ``--world``): export and import check names only when
    a world is named.  Unset options take the world's own defaults (office
    and door: scenario 1, deterministic, minimal skills).
    """
    g = p.add_argument_group("world")
    world_help = "world name, plugin name or module:Factory"
    world_help += f" (default: {default})" if default else " (default: none, skill names are not checked)"
    g.add_argument("--world", "-w", default=default, metavar="NAME", help=world_help)
    g.add_argument("--scenario", "-s", type=positive_int, default=None, metavar="N",
                   help="the world's scenario (office: 1, 2 or 3; door: 1 or 2; default 1)")
    if profile:
        g.add_argument("--profile", default=None, metavar="NAME",
                       help="failure profile: deterministic (default), stochastic-1/2/3 or custom:p_drop=0.1,...")
    g.add_argument("--skills", default=None, metavar="SET",
                   help="skill set (office: minimal (default), noise7, noise14, safe, all)")
    g.add_argument("--world-option", "-o", action="append", default=[], metavar="KEY=VALUE", dest="world_option",
                   help="another option of the world factory, e.g. -o profile=stochastic-1; VALUE is read as "
                        "JSON when it is JSON, else as text (repeatable)")
    return g


def _value(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text


def world_options(args: argparse.Namespace) -> dict[str, Any]:
    """The world factory's keyword options given on the command line (unset ones left to the world)."""
    opts: dict[str, Any] = {}
    for name in ("scenario", "profile", "skills"):
        v = getattr(args, name, None)
        if v is not None:
            opts[name] = v
    for item in getattr(args, "world_option", None) or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--world-option {item!r}: expected KEY=VALUE")
        if key in ("name", "world"):
            raise ConfigError(f"--world-option {item!r}: the world is chosen with --world, not a world option")
        if key in opts and key in ("scenario", "profile", "skills"):
            raise ConfigError(f"--world-option {item!r}: {key} is given twice (--{key} and --world-option)")
        opts[key] = _value(value)
    return opts


def world_from_args(args: argparse.Namespace) -> Any:
    """The world the options name, or None when the command's world is optional and none was given."""
    from ..world import make_world

    name = getattr(args, "world", None)
    if not name:
        return None
    return make_world(name, **world_options(args))


# -- tree inputs --------------------------------------------------------------------------------------------------


def input_path(text: str) -> str:
    """An argparse ``type`` for a file to read: refuses names no file system takes (empty, a NUL byte)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must be a file name, not an empty string")
    if "\x00" in text:
        raise argparse.ArgumentTypeError(f"must be a file name, not {text!r} (it holds a NUL byte)")
    return text


def add_tree_inputs(p: argparse.ArgumentParser) -> None:
    """A positional TREE (optional) and ``--trees FILE``: exactly one of them is needed."""
    p.add_argument("tree", nargs="?", metavar="TREE",
                   help="a tree: compact `f( a? s( b c ) )`, list `['f(', ...]` or functional form")
    p.add_argument("--trees", metavar="FILE", type=input_path,
                   help="a UTF-8 file with one tree per line (blank lines and '#' comments skipped)")


def tree_inputs(args: argparse.Namespace) -> tuple[Any, ...]:
    """The trees of TREE or ``--trees FILE`` as ``bt.TreeLine`` values (line 0 for a TREE argument)."""
    from ..bt import TreeLine, read_tree_lines

    tree, trees = getattr(args, "tree", None), getattr(args, "trees", None)
    if (tree is None) == (trees is None):
        raise ConfigError("give either a TREE or --trees FILE")
    if tree is not None:
        if not tree.strip():
            raise ConfigError("TREE is empty: expected a tree such as \"s( a b )\"")
        return (TreeLine(0, tree),)
    return read_tree_lines(trees)


def read_tree_spec(spec: str, catalogue: Any = None) -> Any:
    """A TREE argument that is a file (tree text in any form, BT.CPP ``.xml``, ``.json``) or the tree text itself."""
    from ..bt import parse, read_tree_text
    from ..export import from_btcpp_xml, from_json

    text = spec
    if len(spec) < 4096 and "(" not in spec and "[" not in spec:
        if not Path(spec).exists():
            raise ConfigError(f"tree {spec!r}: no such file, and not a tree text")
        text = read_tree_text(spec)
    stripped = text.lstrip("\ufeff \t\r\n")
    if stripped.startswith("<"):
        return from_btcpp_xml(text, catalogue=catalogue)
    if stripped.startswith("{"):
        return from_json(text)
    return parse(text, catalogue.names if catalogue is not None else None)


# -- output paths -------------------------------------------------------------------------------------------------


def _nearest_existing(path: Path) -> Path:
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    return probe


def _probe_writable(folder: Path, what: str) -> None:
    # os.access lies for root and for read-only mounts: create and remove a file instead
    try:
        fd, name = tempfile.mkstemp(prefix=".llmgpbt-probe-", dir=folder)
    except OSError as exc:
        raise ConfigError(f"{what}: cannot write in {str(folder)!r}: {exc.strerror or exc}") from None
    os.close(fd)
    try:
        os.unlink(name)
    except OSError:
        pass


def check_out_path(path: "str | os.PathLike[str]", kind: str = "folder", *, flag: str = "--out") -> Path:
    """``path`` as an output ``"folder"`` or ``"file"``, refused with a clear ConfigError when it cannot be one.

    A folder: not an existing file; created later with its parents, so the
    nearest existing ancestor must be a writable folder.  A file: not an
    existing folder; its parent folder must exist and be writable.  Nothing
    is created.
    """
    if kind not in ("folder", "file"):
        raise ValueError(f"kind must be 'folder' or 'file', not {kind!r}")
    what = f"{flag} {str(path)!r}"
    if not str(path).strip():
        raise ConfigError(f"{flag}: expected a {kind} path, got an empty string")
    if "\x00" in str(path):
        raise ConfigError(f"{what}: a path cannot hold a NUL byte")
    try:
        return (_check_folder if kind == "folder" else _check_file)(Path(path), what)
    except OSError as exc:  # a folder on the way that cannot be searched (permission), a name too long ...
        raise ConfigError(f"{what}: cannot use this path: {exc.strerror or exc}") from None


def _check_folder(p: Path, what: str) -> Path:
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{what} is a file: expected a folder (a new or existing one)")
    base = _nearest_existing(p)
    if not base.is_dir():
        raise ConfigError(f"{what}: {str(base)!r} is a file, so no folder can be made below it")
    _probe_writable(base, what)
    return p


def _check_file(p: Path, what: str) -> Path:
    if p.is_dir():
        raise ConfigError(f"{what} is a folder: expected a file name")
    parent = p.parent
    if not parent.exists():
        raise ConfigError(f"{what}: the folder {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise ConfigError(f"{what}: {str(parent)!r} is a file, not a folder")
    _probe_writable(parent, what)
    return p


def _out_type(kind: str, flag: str) -> Callable[[str], Path]:
    def parse(text: str) -> Path:
        try:
            return check_out_path(text, kind, flag=flag)
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = f"{kind} path"
    return parse


def add_out_option(p: Any, kind: str = "folder", *, default: str | None = None, help: str | None = None,
                   flags: Sequence[str] = ("--out",), metavar: str | None = None) -> None:
    """``--out`` as an output folder or file, checked by ``check_out_path`` when the options are parsed.

    A string ``default`` is checked too (argparse converts it when the
    option is not given); a computed default (None here) is the command's to
    check with ``check_out_path``.
    """
    metavar = metavar or ("DIR" if kind == "folder" else "FILE")
    p.add_argument(*flags, type=_out_type(kind, flags[0]), default=default, metavar=metavar,
                   help=help or f"output {kind}" + (f" (default: {default})" if default else ""))


# -- output -------------------------------------------------------------------------------------------------------


def print_json(obj: Any) -> None:
    """One JSON object on one line of standard output (NaN refused: JSON has none)."""
    sys.stdout.write(json.dumps(obj, allow_nan=False, default=str) + "\n")
    sys.stdout.flush()


def format_clock(seconds: float) -> str:
    """``m:ss`` or ``h:mm:ss``."""
    s = max(0, int(round(seconds)))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress of a search: a one-line bar on a terminal, a plain line every 5 % otherwise.

    ``total`` counts ``unit``: ``"generation"`` (the record's ``generation``)
    or ``"episodes"`` (the record's ``episodes``, for searches with an
    episode budget).  Elapsed time is measured from the first record; the
    remaining time assumes the rate seen so far (so a resumed run is
    estimated from its own pace, not from the records it resumed).
    """

    def __init__(self, total: int, stream: Any, quiet: bool, *, unit: str = "generation") -> None:
        if unit not in ("generation", "episodes"):
            raise ValueError(f"unit must be 'generation' or 'episodes', not {unit!r}")
        self.total = max(1, total)
        self.unit = unit
        self.stream = stream
        self.quiet = quiet
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.every = max(1, self.total // 20)
        self.next_line = 0
        self.last = 0.0
        self.drawn = False
        self._start: tuple[float, int] | None = None

    def _times(self, done: int) -> tuple[float, float | None]:
        now = time.monotonic()
        if self._start is None:
            self._start = (now, done)
        t0, d0 = self._start
        elapsed = now - t0
        rate = (done - d0) / elapsed if elapsed > 0 and done > d0 else None
        remaining = max(0, self.total - done) / rate if rate else None
        return elapsed, remaining

    def _clocks(self, done: int) -> str:
        elapsed, remaining = self._times(done)
        left = format_clock(remaining) if remaining is not None else "?"
        return f"elapsed {format_clock(elapsed)} remaining {left}"

    def __call__(self, rec: dict) -> None:
        if self.quiet:
            return
        done = int(rec.get(self.unit, rec.get("generation", 0)) or 0)
        clocks = self._clocks(done)
        best = rec.get("best_fitness", float("nan"))
        label = "gen" if self.unit == "generation" else "episodes"
        if self.tty:
            now = time.monotonic()
            if now - self.last < 0.1 and done < self.total:
                return
            self.last = now
            width = 30
            filled = int(width * min(done, self.total) / self.total)
            bar = "#" * filled + "-" * (width - filled)
            extra = f"  episodes {rec['episodes']}" if self.unit == "generation" and "episodes" in rec else ""
            self.stream.write(f"\r[{bar}] {label} {done}/{self.total}{extra}  best {best:.3f}  {clocks} ")
            self.stream.flush()
            self.drawn = True
        elif done >= self.next_line or done >= self.total:
            self.next_line = (done // self.every + 1) * self.every
            parts = [f"{self.unit} {done}/{self.total}"]
            if self.unit == "generation" and "episodes" in rec:
                parts.append(f"episodes {rec['episodes']}")
            parts.append(f"best {best:.4f}")
            if "mean_fitness" in rec:
                parts.append(f"mean {rec['mean_fitness']:.2f}")
            self.stream.write(" ".join(parts) + f" {clocks}\n")
            self.stream.flush()

    def close(self) -> None:
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False
