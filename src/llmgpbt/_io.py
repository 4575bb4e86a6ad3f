"""File writing shared by every subpackage: one atomic write, one JSON writer.

A file written here is either the old one or the new one, never a torn
mixture: data goes to a temporary file in the same folder, is flushed and
fsynced, then renamed over the target.  Write failures (permission, full
disk) become :class:`ConfigError` naming the file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from ._errors import ConfigError

__all__ = ["atomic_write", "write_json", "json_bytes"]


def atomic_write(path: "str | os.PathLike[str]", data: "bytes | str") -> None:
    """Write ``data`` to ``path`` through a temporary file, ``fsync`` and ``os.replace``."""
    path = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise ConfigError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None


def json_bytes(obj: Any) -> bytes:
    """``obj`` as indented JSON text with a trailing newline."""
    return (json.dumps(obj, indent=2, default=str) + "\n").encode()


def write_json(path: "str | os.PathLike[str]", obj: Any) -> None:
    """``obj`` as JSON at ``path``, atomically."""
    atomic_write(path, json_bytes(obj))
