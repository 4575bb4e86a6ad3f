"""Files shared by every subpackage: one atomic write, one JSON writer, one JSON-object reader.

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

__all__ = ["atomic_write", "write_json", "json_bytes", "read_json_object"]


def atomic_write(path: "str | os.PathLike[str]", data: "bytes | str") -> None:
    """Write ``data`` to ``path`` through a temporary file, ``fsync`` and ``os.replace``."""
    path = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    # the process id keeps two writers of one path from sharing a temporary file
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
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


def read_json_object(path: "str | os.PathLike[str]", what: str = "settings") -> dict:
    """The JSON object stored at ``path``; unreadable text or anything but an object is a ConfigError."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"cannot read {str(path)!r}: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{str(path)!r}: expected a JSON object of {what}")
    return data
