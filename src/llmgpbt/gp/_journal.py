"""The compact fitness journal: every tree a run has evaluated, in compressed chunks.

A chunk holds a batch of journal entries ``(tree, fitness)``; ``fitness``
is ``None`` when the value need not be stored because the engine can
recompute it exactly (a tree's fitness is a pure function of the run's seed
and the tree), a float when it cannot (values given by the caller, e.g. the
LLM filter's).  Trees are sorted and written as indexes into the chunk's own
token table, then the chunk is zlib-compressed: about 5 bytes per tree
instead of 150 as text.

Chunk layout before compression: the token table as a JSON list and a
newline; then the count of value-less trees and the trees; then the count of
valued trees and, for each, the tree and its fitness as an 8-byte IEEE
double.  A tree is its token count and one (two when the table has more than
255 tokens) byte(s) per token; counts are LEB128 varints.  In a file each
chunk is framed as ``b"J"``, a 4-byte big-endian length, the compressed bytes.
"""

from __future__ import annotations

import json
import struct
import zlib
from typing import Iterable, Iterator, Sequence

from .._errors import ConfigError

__all__ = ["encode_chunk", "decode_chunk", "frame", "read_frames", "Entry"]

Entry = tuple[tuple[str, ...], "float | None"]

_MAGIC = b"J"
_HEADER = struct.Struct(">I")
_DOUBLE = struct.Struct("<d")


def _varint(n: int) -> bytes:
    out = bytearray()
    while n >= 0x80:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


class _Reader:
    """Reads varints, trees and doubles from a chunk's bytes; any overrun is a ConfigError."""

    def __init__(self, data: bytes, pos: int, table: Sequence[str], width: int) -> None:
        self.data, self.pos, self.table, self.width = data, pos, table, width

    def varint(self) -> int:
        shift = value = 0
        while True:
            byte = self.data[self.pos]
            self.pos += 1
            value |= (byte & 0x7F) << shift
            if byte < 0x80:
                return value
            shift += 7

    def take(self, n: int) -> bytes:
        end = self.pos + n
        if end > len(self.data):
            raise IndexError("chunk ends early")
        part = self.data[self.pos:end]
        self.pos = end
        return part

    def tree(self) -> tuple[str, ...]:
        n = self.varint()
        raw = self.take(n * self.width)
        if self.width == 1:
            return tuple(map(self.table.__getitem__, raw))
        return tuple(self.table[int.from_bytes(raw[i:i + 2], "big")] for i in range(0, len(raw), 2))


def encode_chunk(entries: Iterable[Entry]) -> bytes:
    """The compressed chunk of ``entries`` (order is not kept: a journal is a set)."""
    entries = list(entries)
    plain = sorted({tuple(t) for t, f in entries if f is None})
    valued = sorted((tuple(t), float(f)) for t, f in entries if f is not None)
    table = sorted({tok for t in plain for tok in t} | {tok for t, _ in valued for tok in t})
    width = 1 if len(table) <= 256 else 2
    index = {tok: i for i, tok in enumerate(table)}
    parts = [json.dumps(table).encode(), b"\n", _varint(len(plain))]

    def tree_bytes(tree: tuple[str, ...]) -> bytes:
        if width == 1:
            head = bytes((len(tree),)) if len(tree) < 0x80 else _varint(len(tree))
            return head + bytes(map(index.__getitem__, tree))
        return _varint(len(tree)) + b"".join(index[tok].to_bytes(2, "big") for tok in tree)

    parts += [tree_bytes(t) for t in plain]
    parts.append(_varint(len(valued)))
    parts += [tree_bytes(t) + _DOUBLE.pack(f) for t, f in valued]
    return zlib.compress(b"".join(parts), 6)


def decode_chunk(data: bytes) -> list[Entry]:
    """The entries of one compressed chunk; ConfigError when the bytes are not a chunk."""
    try:
        raw = zlib.decompress(data)
        head, sep, _ = raw.partition(b"\n")
        table = json.loads(head)
        if not sep or not isinstance(table, list) or not all(isinstance(t, str) and t for t in table):
            raise ValueError("bad token table")
        reader = _Reader(raw, len(head) + 1, table, 1 if len(table) <= 256 else 2)
        out: list[Entry] = [(reader.tree(), None) for _ in range(reader.varint())]
        for _ in range(reader.varint()):
            tree = reader.tree()
            out.append((tree, _DOUBLE.unpack(reader.take(8))[0]))
        if reader.pos != len(raw) or any(not t for t, _ in out):
            raise ValueError("trailing or empty entries")
    except (zlib.error, ValueError, IndexError, UnicodeDecodeError) as exc:
        raise ConfigError(f"a fitness journal chunk is damaged ({exc})") from None
    return out


def frame(chunk: bytes) -> bytes:
    """A chunk framed for the journal file."""
    return _MAGIC + _HEADER.pack(len(chunk)) + chunk


def read_frames(data: bytes, where: str) -> Iterator[bytes]:
    """The chunks of a journal file's bytes (ConfigError naming ``where`` on a bad frame)."""
    pos = 0
    while pos < len(data):
        if data[pos:pos + 1] != _MAGIC or pos + 5 > len(data):
            raise ConfigError(f"{where}: not a fitness journal (bad frame at byte {pos})")
        (n,) = _HEADER.unpack(data[pos + 1:pos + 5])
        if pos + 5 + n > len(data):
            raise ConfigError(f"{where}: the fitness journal ends inside a chunk (byte {pos})")
        yield data[pos + 5:pos + 5 + n]
        pos += 5 + n
