"""The files of a search run: records as the run goes, a compact fitness journal, checked checkpoints.

A run folder is treated as a small database: one writer at a time (an
exclusive lock held for the run's lifetime), no silent overwrite of an
existing run, and a checkpoint that is checked on load (its schema, a
SHA-256 checksum over its content, the settings and the records and journal
up to its offsets) so that an edited, truncated or mismatched folder is a
clear :class:`ConfigError`, never a wrong result.
"""

from __future__ import annotations

import base64
import csv
import hashlib
import io
import json
import os
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from .._errors import ConfigError
from .._io import atomic_write, json_bytes, read_json_object
from .._lock import LOCK_FILE, FolderLock
from .._plot import plot_curve
from ._journal import Entry, decode_chunk, encode_chunk, frame, read_frames
from ._state import check_fields, check_rng_state, differences

__all__ = ["RunFiles", "RECORD_FIELDS"]

RECORD_FIELDS = ("generation", "episodes", "best_fitness", "mean_fitness", "seconds", "best_tree")
CHECKPOINT_VERSION = 2
#: journal entries kept in the checkpoint itself until there are this many, then written as one chunk
#: (bigger chunks compress hardly better: 5.1 against 5.2 bytes per tree for 8192 and 2048)
CHUNK_TREES = 2048
#: a checkpoint holds a population, a random state and at most one chunk's worth of journal
MAX_CHECKPOINT_BYTES = 64 << 20

_ENVELOPE = {"version": "count", "offsets": "object", "journal_tail": "text", "settings_sha256": "text",
             "checksum": "text"}


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _canonical(obj: Any) -> bytes:
    return json.dumps(obj, sort_keys=True).encode()


def _checksum(state: Mapping[str, Any], digests: Mapping[str, str], body: bytes | None = None) -> str:
    """SHA-256 over the canonical JSON of ``state`` without its checksum (``body``, when already made) and the
    digests of the files it points into."""
    h = hashlib.sha256(body if body is not None else _canonical({k: v for k, v in state.items() if k != "checksum"}))
    for name in sorted(digests):
        h.update(f"\0{name}\0{digests[name]}".encode())
    return h.hexdigest()


def _write_failed(path: Path, exc: OSError) -> ConfigError:
    return ConfigError(f"cannot write {str(path)!r}: {exc.strerror or exc}; the run stopped, its last "
                       f"checkpoint (if any) is intact and can be resumed")


class RunFiles:
    """The files of one run in ``out``.

    ``records.jsonl``: one JSON line per generation / step, flushed as
    written; ``records.csv``: the same table, written when the run ends;
    ``journal.bin``: the compact fitness journal (only when checkpointing;
    removed once the run has finished); ``checkpoint.json``: everything to
    resume, with a checksum; ``settings.json``, ``population.json``,
    ``summary.json``, ``curve.png``; ``lock``: who holds the folder.

    Use: :meth:`open_run` (or :meth:`start`, or :meth:`load_checkpoint` then
    :meth:`reopen`), then :meth:`record` / :meth:`journal` /
    :meth:`checkpoint`, :meth:`finish`, and :meth:`close` in a ``finally``.
    ``force``: :meth:`start` may overwrite a run already in the folder.
    """

    RECORDS_CSV = "records.csv"
    RECORDS_JSONL = "records.jsonl"
    JOURNAL = "journal.bin"
    CHECKPOINT = "checkpoint.json"
    SETTINGS = "settings.json"
    POPULATION = "population.json"
    SUMMARY = "summary.json"
    CURVE = "curve.png"
    LOCK = LOCK_FILE
    _OLD = ("cache.tsv",)  # earlier versions' journal

    def __init__(self, out: "str | os.PathLike[str]", journal: bool = True, *, force: bool = False) -> None:
        self.dir = Path(out)
        self.journal_enabled = journal
        self.force = force
        #: the checkpoint just loaded has no journal any more (the run had finished)
        self.journal_dropped = False
        self._lock = FolderLock(self.dir)
        self._jsonl: Any = None
        self._journal: Any = None
        self._hashes = {self.RECORDS_JSONL: hashlib.sha256(), self.JOURNAL: hashlib.sha256()}
        self._pending: list[Entry] = []
        self._settings_sha = ""
        self._loaded: tuple[list[dict], dict, list[Entry]] | None = None
        self._covered: dict[str, int | None] = {}

    # ------------------------------------------------------------ inspecting
    def has_run(self) -> bool:
        return any((self.dir / n).is_file() for n in (self.SETTINGS, self.RECORDS_JSONL, self.CHECKPOINT))

    def has_checkpoint(self) -> bool:
        return (self.dir / self.CHECKPOINT).is_file()

    def read_settings(self) -> dict | None:
        path = self.dir / self.SETTINGS
        if not path.is_file():
            return None
        return read_json_object(path)

    def _started(self) -> str:
        for name in (self.SETTINGS, self.RECORDS_JSONL, self.CHECKPOINT):
            try:
                return time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime((self.dir / name).stat().st_mtime))
            except OSError:
                continue
        return "at an unknown time"

    # ------------------------------------------------------------ opening
    def open_run(self, settings: Mapping[str, Any], resume: bool,
                 check: "Callable[[dict], None] | None" = None) -> tuple[dict, list[dict], dict] | None:
        """Lock the folder and open the run: a fresh start (returns None), or with ``resume`` the checkpoint.

        Resuming checks that the folder holds a run with a checkpoint, that
        ``settings`` equal the run's (a difference names each setting), the
        checkpoint (:meth:`load_checkpoint`), then ``check(state)`` (the
        method's own fields), and only then cuts the files back to the
        checkpoint: returns ``(state, records, cache)`` as :meth:`reopen`.
        """
        if not resume:
            self.start(settings)
            return None
        if not self.dir.is_dir():
            raise ConfigError(f"cannot resume {str(self.dir)!r}: the folder does not exist")
        self._lock.acquire()
        if not self.has_run():
            raise ConfigError(f"cannot resume {str(self.dir)!r}: it holds no run")
        if not self.has_checkpoint():
            raise ConfigError(f"cannot resume {str(self.dir)!r}: the run there has no checkpoint (it ran without "
                              f"checkpoints, or was killed before the first); pass --force to start it afresh")
        saved = self.read_settings()  # missing: load_checkpoint says so
        diff = [] if saved is None else differences(saved, json.loads(json_bytes(dict(settings))))
        if diff:
            raise ConfigError(f"cannot resume {str(self.dir)!r}: the run was started with other settings: "
                              + "; ".join(diff) + " (resume with the run's settings, or pass --force to start "
                              "afresh)")
        state = self.load_checkpoint(check)
        records, cache = self.reopen()
        return state, records, cache

    def start(self, settings: Mapping[str, Any]) -> None:
        """A fresh run: the folder locked, an existing run refused unless ``force``, settings written."""
        self._lock.acquire()
        if self.has_run() and not self.force:
            raise ConfigError(f"{str(self.dir)!r} holds a run (started {self._started()}); pass --force to "
                              f"overwrite it or --resume to continue it")
        for name in (self.CHECKPOINT, self.POPULATION, self.SUMMARY, self.CURVE, self.RECORDS_CSV, self.JOURNAL,
                     *self._OLD):
            try:
                (self.dir / name).unlink()
            except FileNotFoundError:
                pass
            except OSError as exc:
                raise _write_failed(self.dir / name, exc) from None
        data = json_bytes(dict(settings))
        atomic_write(self.dir / self.SETTINGS, data)
        self._settings_sha = _sha256(_canonical(json.loads(data)))
        self._open(truncate=True)

    def _open(self, truncate: bool) -> None:
        mode = "wb" if truncate else "ab"
        path = self.dir / self.RECORDS_JSONL
        try:
            self._jsonl = open(path, mode)
            if self.journal_enabled and not self.journal_dropped:
                path = self.dir / self.JOURNAL
                self._journal = open(path, mode)
        except OSError as exc:
            raise _write_failed(path, exc) from None

    def _prefix(self, name: str, offset: int | None) -> bytes:
        if offset is None:
            return b""
        path = self.dir / name
        try:
            data = path.read_bytes()
        except OSError:
            raise ConfigError(f"cannot resume: {path} is missing (the checkpoint covers {offset} bytes of it)") from None
        if len(data) < offset:
            raise ConfigError(f"cannot resume: {path} holds {len(data)} bytes, fewer than the {offset} the "
                              f"checkpoint covers")
        return data[:offset]

    def _read_checkpoint(self) -> dict:
        path = self.dir / self.CHECKPOINT
        try:
            if path.stat().st_size > MAX_CHECKPOINT_BYTES:
                raise ValueError(f"larger than {MAX_CHECKPOINT_BYTES} bytes, the most this version reads (a "
                                 f"refinement search reaches it after about 800,000 episodes; see docs/reliability.md)")
            state = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(f"cannot read checkpoint {path}: {exc}") from None
        check_fields(state, {"version": "count"}, str(path))
        if state["version"] != CHECKPOINT_VERSION:
            raise ConfigError(f"{path} is a checkpoint of another llmgpbt version (format {state['version']}, "
                              f"this version reads {CHECKPOINT_VERSION}); pass --force to start afresh")
        check_fields(state, _ENVELOPE, str(path))
        offsets = state["offsets"]
        check_fields(offsets, {self.RECORDS_JSONL: "count"}, f"{path}: offsets")
        if offsets.get(self.JOURNAL) is not None:
            check_fields(offsets, {self.JOURNAL: "count"}, f"{path}: offsets")
        return state

    def load_checkpoint(self, check: "Callable[[dict], None] | None" = None) -> dict:
        """The checkpoint's state after checking its envelope, ``check(state)`` (the method's own fields,
        see ``_state``), the settings and the checksum (ConfigError otherwise).

        The records and journal it covers are read too (see :meth:`reopen`).
        """
        self._lock.acquire()
        path = self.dir / self.CHECKPOINT
        state = self._read_checkpoint()
        if check is not None:
            check(state)
        saved = self.read_settings()
        if saved is None:
            raise ConfigError(f"cannot resume: {self.dir / self.SETTINGS} is missing; the run's settings are "
                              f"needed to continue it (pass --force to start afresh)")
        self._settings_sha = _sha256(_canonical(saved))
        if self._settings_sha != state["settings_sha256"]:
            raise ConfigError(f"cannot resume: {self.dir / self.SETTINGS} was changed since the checkpoint")
        offsets = state["offsets"]
        self.journal_dropped = offsets.get(self.JOURNAL) is None
        jsonl = self._prefix(self.RECORDS_JSONL, offsets[self.RECORDS_JSONL])
        journal = self._prefix(self.JOURNAL, offsets.get(self.JOURNAL))
        digests = {self.RECORDS_JSONL: _sha256(jsonl), self.JOURNAL: _sha256(journal)}
        if _checksum(state, digests) != state["checksum"]:
            raise ConfigError(f"cannot resume: {path} or the records and fitness journal it covers were "
                              f"changed since it was written (checksum mismatch)")
        self._hashes = {self.RECORDS_JSONL: hashlib.sha256(jsonl), self.JOURNAL: hashlib.sha256(journal)}
        self._covered = {self.RECORDS_JSONL: offsets[self.RECORDS_JSONL], self.JOURNAL: offsets.get(self.JOURNAL)}
        self._loaded = (self._parse_records(jsonl), *self._parse_journal(journal, state["journal_tail"]))
        return _python_forms(state, str(path))

    def _parse_records(self, data: bytes) -> list[dict]:
        records = []
        for i, line in enumerate(data.splitlines(), 1):
            try:
                rec = json.loads(line)
            except ValueError:
                rec = None
            if not isinstance(rec, dict):
                raise ConfigError(f"cannot resume: line {i} of {self.dir / self.RECORDS_JSONL} is not a record")
            records.append(rec)
        return records

    def _parse_journal(self, data: bytes, tail: str) -> tuple[dict, list[Entry]]:
        cache: dict = {}
        where = str(self.dir / self.JOURNAL)
        for chunk in read_frames(data, where):
            cache.update(decode_chunk(chunk))
        try:
            raw = base64.b64decode(tail, validate=True)
        except ValueError:
            raise ConfigError(f"{self.dir / self.CHECKPOINT}: field 'journal_tail' is not base64 text") from None
        pending = decode_chunk(raw) if raw else []
        cache.update(pending)
        return cache, pending

    def reopen(self, offsets: Mapping[str, Any] | None = None) -> tuple[list[dict], dict]:
        """Resume after :meth:`load_checkpoint`: cut records and journal back to the checkpoint.

        Returns ``(records, cache)``: the records up to the checkpoint and the
        journal as a dict tree -> fitness (``None`` where the value was not
        stored: the engine recomputes it).  ``offsets`` is accepted for
        compatibility; the checkpoint's own are used.
        """
        if self._loaded is None:
            raise ConfigError("reopen needs load_checkpoint first")
        records, cache, pending = self._loaded
        self._loaded = None
        if self.journal_dropped:  # left over if the run ended between its last checkpoint and the removal
            self._drop_journal()
        for name, size in self._covered.items():
            if size is None:
                continue
            path = self.dir / name
            try:
                with open(path, "r+b") as fh:
                    fh.truncate(size)
            except OSError as exc:
                raise _write_failed(path, exc) from None
        self._open(truncate=False)
        self._pending = list(pending)
        return records, cache

    # ------------------------------------------------------------ writing
    def _write(self, fh: Any, name: str, data: bytes) -> None:
        try:
            fh.write(data)
            fh.flush()
        except OSError as exc:
            raise _write_failed(self.dir / name, exc) from None
        self._hashes[name].update(data)

    def record(self, rec: Mapping[str, Any]) -> None:
        """Append one record (a JSON line, flushed)."""
        self._write(self._jsonl, self.RECORDS_JSONL, (json.dumps(dict(rec)) + "\n").encode())

    def journal(self, entries: Iterable[Entry]) -> None:
        """Add evaluated trees ``(tree, fitness or None)`` to the journal (durable at the next checkpoint)."""
        if self.journal_enabled:
            self._pending.extend((tuple(t), None if f is None else float(f)) for t, f in entries)

    def checkpoint(self, state: Mapping[str, Any], final: bool = False) -> None:
        """Make everything so far durable and write ``state`` with offsets and checksum atomically.

        ``final``: the run has finished: the journal is dropped (a finished
        run needs no fitness cache to be resumed: it is only reported).
        """
        if self._journal is not None and len(self._pending) >= CHUNK_TREES and not final:
            self._write(self._journal, self.JOURNAL, frame(encode_chunk(self._pending)))
            self._pending = []
        offsets: dict[str, int | None] = {}
        for name, fh in ((self.RECORDS_JSONL, self._jsonl), (self.JOURNAL, self._journal)):
            if fh is None or (final and name == self.JOURNAL):
                offsets[name] = None
                continue
            try:
                fh.flush()
                os.fsync(fh.fileno())
            except OSError as exc:
                raise _write_failed(self.dir / name, exc) from None
            offsets[name] = fh.tell()
        tail = "" if final or not self._pending else base64.b64encode(encode_chunk(self._pending)).decode()
        full = dict(state, version=CHECKPOINT_VERSION, offsets=offsets, journal_tail=tail,
                    settings_sha256=self._settings_sha)
        digests = {n: (self._hashes[n].hexdigest() if offsets[n] is not None else _sha256(b"")) for n in offsets}
        # plain JSON, not pickle: a run folder can be shared and resumed without trusting code in it.  The file
        # is the canonical form the checksum is taken over, with the checksum added at its end: one
        # serialisation of a state that grows with the run, not two (the reader re-canonicalises what it parsed)
        body = _canonical(full)
        checksum = _checksum(full, digests, body)
        atomic_write(self.dir / self.CHECKPOINT, body[:-1] + f', "checksum": "{checksum}"}}'.encode())
        if final:
            self._drop_journal()

    def _drop_journal(self) -> None:
        if self._journal is not None:
            self._journal.close()
            self._journal = None
        self._pending = []
        self.journal_dropped = True
        try:
            (self.dir / self.JOURNAL).unlink()
        except OSError:
            pass  # a leftover journal is ignored: the checkpoint no longer refers to it

    def finish(self, population: Sequence[tuple], fitness: Sequence[float], summary: Mapping[str, Any],
               records: Sequence[Mapping[str, Any]], title: str = "") -> None:
        """The final files: population, summary, the records as CSV, the curve."""
        pop = [{"tree": " ".join(t), "fitness": f} for t, f in zip(population, fitness)]
        atomic_write(self.dir / self.POPULATION, json_bytes(pop))
        atomic_write(self.dir / self.SUMMARY, json_bytes(dict(summary)))
        atomic_write(self.dir / self.RECORDS_CSV, records_csv(records))
        plot_curve(self.dir / self.CURVE, [r["episodes"] for r in records], [r["best_fitness"] for r in records],
                   title=title)

    def close(self) -> None:
        """Close the files and release the folder's lock."""
        for fh in (self._jsonl, self._journal):
            if fh is not None and not fh.closed:
                try:
                    fh.close()
                except OSError:
                    pass
        self._lock.release()


def _python_forms(state: dict, where: str) -> dict:
    """JSON has no tuples: a random generator's state and population trees come back as lists."""
    if isinstance(state.get("rng"), list):  # not yet converted by the method's own check
        check_fields(state, {"rng": "rng"}, where)
        state["rng"] = check_rng_state(state["rng"], where)
    population = state.get("population")
    if isinstance(population, list) and all(isinstance(t, (list, tuple)) for t in population):
        state["population"] = [tuple(t) for t in population]
    return state


def records_csv(records: Sequence[Mapping[str, Any]]) -> bytes:
    """The records as CSV text (floats in full precision)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(RECORD_FIELDS)
    for rec in records:
        writer.writerow([repr(rec[k]) if isinstance(rec.get(k), float) else rec.get(k, "") for k in RECORD_FIELDS])
    return buf.getvalue().encode()
