"""An exclusive lock on a run folder for a run's lifetime, shared by every writer of run folders.

The lock is ``fcntl.flock`` on a ``lock`` file in the folder, held open
while the run writes there: the kernel releases it when the process ends,
however it ends, so a killed run never leaves a stale lock behind.  The
file says who holds it (pid, host, command line, since when) so that a
second writer is refused at once with a message naming the holder.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
import time
import weakref
from pathlib import Path
from typing import IO, Iterator

from ._errors import ConfigError

__all__ = ["LOCK_FILE", "FolderLock", "run_lock"]

LOCK_FILE = "lock"

try:  # POSIX; elsewhere the folder is not locked (documented)
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


_HELD: "weakref.WeakSet[FolderLock]" = weakref.WeakSet()


def _drop_inherited() -> None:
    """In a forked child (e.g. a worker process): let go of the parent's locks.

    A flock belongs to the open file, which a fork shares: without this a
    worker would keep the folder locked after the run released it.  The
    descriptor is pointed at /dev/null rather than closed, so the child's
    copy of the file object closes something harmless.
    """
    for lock in list(_HELD):
        if lock._fh is not None:
            null = os.open(os.devnull, os.O_RDWR)
            try:
                os.dup2(null, lock._fh.fileno())
            finally:
                os.close(null)
            lock._fh = None
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_drop_inherited)


def _holder_text(path: Path) -> str:
    try:
        info = json.loads(path.read_text())
        return (f"pid {info['pid']} on {info['host']} since {info['since']} "
                f"(command: {info['command']})")
    except (OSError, ValueError, KeyError, TypeError):
        return "another process (its details are not readable yet)"


class FolderLock:
    """The exclusive lock of one folder; :meth:`acquire` refuses at once if another holder has it."""

    def __init__(self, folder: "str | os.PathLike[str]", what: str = "run") -> None:
        self.folder = Path(folder)
        self.what = what
        self._fh: IO[str] | None = None

    @property
    def held(self) -> bool:
        return self._fh is not None

    def acquire(self) -> None:
        """Create the folder if needed and take its lock (idempotent); ConfigError if someone else holds it."""
        if self._fh is not None:
            return
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            fh = open(self.folder / LOCK_FILE, "a+")
        except OSError as exc:
            raise ConfigError(f"cannot use {str(self.folder)!r} as the {self.what} folder: "
                              f"{exc.strerror or exc}") from None
        if fcntl is not None:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                raise ConfigError(f"{str(self.folder)!r} is in use by another {self.what}: "
                                  f"{_holder_text(self.folder / LOCK_FILE)}; wait for it to end or "
                                  f"use another folder") from None
        self._fh = fh
        _HELD.add(self)
        info = {"pid": os.getpid(), "host": socket.gethostname(), "command": " ".join(sys.argv),
                "since": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        try:
            fh.seek(0)
            fh.truncate()
            fh.write(json.dumps(info) + "\n")
            fh.flush()
        except OSError:
            pass  # the lock itself is held; only the holder's description could not be written

    def release(self) -> None:
        """Release the lock (the file stays: removing it would race with a new holder)."""
        if self._fh is not None:
            self._fh.close()  # closing the descriptor releases the flock
            self._fh = None
        _HELD.discard(self)


@contextlib.contextmanager
def run_lock(folder: "str | os.PathLike[str]", what: str = "run") -> Iterator[FolderLock]:
    """``with run_lock(folder): ...``: hold ``folder``'s exclusive lock for the block."""
    lock = FolderLock(folder, what)
    lock.acquire()
    try:
        yield lock
    finally:
        lock.release()
