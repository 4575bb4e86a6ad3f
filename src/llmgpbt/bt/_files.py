"""Reading tree files: bounded, in chunks, with errors that name the file and line."""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass

from .._errors import ConfigError
from ._limits import MAX_LINE_BYTES, MAX_TREE_FILE_BYTES

__all__ = ["TreeLine", "read_tree_lines", "read_tree_text"]

_CHUNK = 1 << 16
_BOM = b"\xef\xbb\xbf"


@dataclass(frozen=True, slots=True)
class TreeLine:
    """One tree of a trees file: its 1-based line number and its text (stripped)."""

    line_no: int
    text: str


def _open(path: "str | os.PathLike[str]", what: str, max_bytes: int):
    try:
        fh = open(path, "rb")
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {str(path)!r}: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fh.fileno())
    except OSError as exc:  # pragma: no cover - fstat of an open file does not fail in practice
        fh.close()
        raise ConfigError(f"cannot read {what} {str(path)!r}: {exc.strerror or exc}") from None
    if stat.S_ISDIR(info.st_mode):
        fh.close()
        raise ConfigError(f"cannot read {what} {str(path)!r}: it is a folder, expected a file")
    if stat.S_ISREG(info.st_mode) and info.st_size > max_bytes:
        fh.close()
        raise ConfigError(f"{what} {str(path)!r} has {info.st_size} bytes: the limit is {max_bytes}")
    return fh


def _chunks(fh, path, what: str, max_bytes: int):
    """The file's bytes in chunks; stops with an error once more than ``max_bytes`` were read."""
    total = 0
    while True:
        try:
            block = fh.read(_CHUNK)
        except OSError as exc:
            raise ConfigError(f"cannot read {what} {str(path)!r}: {exc.strerror or exc}") from None
        if not block:
            return
        total += len(block)
        if total > max_bytes:
            raise ConfigError(f"{what} {str(path)!r} is larger than the limit of {max_bytes} bytes")
        yield block


def _decode(raw: bytes, path, what: str, line_no: int | None) -> str:
    if line_no == 1 or line_no is None:
        raw = raw[len(_BOM):] if raw.startswith(_BOM) else raw  # a UTF-8 BOM is not part of the text
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        where = f"{path}:{line_no}" if line_no is not None else str(path)
        raise ConfigError(f"{where}: {what} is not UTF-8 text (byte {exc.start})") from None


def _raw_lines(path, what: str, max_bytes: int, max_line: int):
    """(line number, raw bytes) of every line, refusing a line over ``max_line`` bytes as soon as it is seen."""
    def too_long(line_no: int) -> ConfigError:
        return ConfigError(f"{path}:{line_no}: the line is longer than the limit of {max_line} bytes")

    with _open(path, what, max_bytes) as fh:
        pending = b""  # the line read so far (never longer than max_line)
        line_no = 1
        for block in _chunks(fh, path, what, max_bytes):
            parts = (pending + block).split(b"\n")
            pending = parts.pop()
            for part in parts:
                if len(part) > max_line:
                    raise too_long(line_no)
                yield line_no, part
                line_no += 1
            if len(pending) > max_line:
                raise too_long(line_no)
        if pending:
            yield line_no, pending


def read_tree_lines(
    path: "str | os.PathLike[str]",
    *,
    what: str = "trees file",
    max_bytes: int = MAX_TREE_FILE_BYTES,
    max_line: int = MAX_LINE_BYTES,
) -> tuple[TreeLine, ...]:
    """The trees of a file, one per line: blank lines and ``#`` comments skipped.

    UTF-8 (a BOM is accepted).  Read in bounded chunks: a file over
    ``max_bytes`` or a line over ``max_line`` bytes (``/dev/zero``, a huge
    file) is refused as soon as the limit is passed.  Raises
    :class:`~llmgpbt.ConfigError` naming the file (and the line) when the
    file cannot be read, is not UTF-8, is over a limit or holds no tree.
    """
    out: list[TreeLine] = []
    for line_no, raw in _raw_lines(path, what, max_bytes, max_line):
        text = _decode(raw, path, what, line_no).strip()
        if text and not text.startswith("#"):
            out.append(TreeLine(line_no, text))
    if not out:
        raise ConfigError(f"{what} {str(path)!r} holds no tree: expected one tree per line ('#' starts a comment)")
    return tuple(out)


def read_tree_text(
    path: "str | os.PathLike[str]", *, what: str = "tree file", max_bytes: int = MAX_TREE_FILE_BYTES
) -> str:
    """The whole text of a tree file (tree text, JSON or XML), UTF-8 (BOM accepted), at most ``max_bytes``.

    Raises :class:`~llmgpbt.ConfigError` naming the file when it cannot be
    read, is not UTF-8, is over the limit or is empty.
    """
    with _open(path, what, max_bytes) as fh:
        raw = b"".join(_chunks(fh, path, what, max_bytes))
    text = _decode(raw, path, what, None)
    if not text.strip():
        raise ConfigError(f"{what} {str(path)!r} is empty: expected a tree")
    return text
