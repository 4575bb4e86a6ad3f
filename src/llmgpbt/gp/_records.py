"""Run records: per-generation CSV/JSONL written as the run goes, checkpoints, final files, the curve."""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .._errors import ConfigError

__all__ = ["RunFiles", "plot_curve", "RECORD_FIELDS", "atomic_write"]

RECORD_FIELDS = ("generation", "episodes", "best_fitness", "mean_fitness", "seconds", "best_tree")
CHECKPOINT_VERSION = 1


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace``."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _json_bytes(obj: Any) -> bytes:
    return (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode()


class RunFiles:
    """The files of one run in ``out``.

    ``records.csv`` / ``records.jsonl``: one row per generation, flushed as
    written; ``cache.tsv``: the fitness journal (``fitness<TAB>tree``, only
    when checkpointing); ``checkpoint.json``: everything to resume;
    ``settings.json``, ``population.json``, ``summary.json``, ``curve.png``.
    """

    RECORDS_CSV = "records.csv"
    RECORDS_JSONL = "records.jsonl"
    CACHE = "cache.tsv"
    CHECKPOINT = "checkpoint.json"
    SETTINGS = "settings.json"
    POPULATION = "population.json"
    SUMMARY = "summary.json"
    CURVE = "curve.png"

    def __init__(self, out: "str | os.PathLike[str]", journal: bool) -> None:
        self.dir = Path(out)
        self.journal_enabled = journal
        self._csv = self._jsonl = self._cache = None
        self._writer: Any = None

    # -- opening
    def _prepare_dir(self) -> None:
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"cannot create output directory {str(self.dir)!r}: {exc}") from None
        if not os.access(self.dir, os.W_OK):
            raise ConfigError(f"output directory {str(self.dir)!r} is not writable")

    def has_checkpoint(self) -> bool:
        return (self.dir / self.CHECKPOINT).is_file()

    def read_settings(self) -> dict | None:
        path = self.dir / self.SETTINGS
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(f"cannot read {path}: {exc}") from None

    def start(self, settings: Mapping[str, Any]) -> None:
        """A fresh run: settings written, records (and journal) truncated."""
        self._prepare_dir()
        for name in (self.CHECKPOINT, self.POPULATION, self.SUMMARY, self.CURVE):
            try:
                (self.dir / name).unlink()
            except FileNotFoundError:
                pass
        atomic_write(self.dir / self.SETTINGS, _json_bytes(dict(settings)))
        self._csv = open(self.dir / self.RECORDS_CSV, "w", newline="")
        self._jsonl = open(self.dir / self.RECORDS_JSONL, "w")
        self._writer = csv.writer(self._csv)
        self._writer.writerow(RECORD_FIELDS)
        self._csv.flush()
        if self.journal_enabled:
            self._cache = open(self.dir / self.CACHE, "w")

    def load_checkpoint(self) -> dict:
        path = self.dir / self.CHECKPOINT
        try:
            state = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(f"cannot read checkpoint {path}: {exc}") from None
        if not isinstance(state, dict) or state.get("version") != CHECKPOINT_VERSION:
            raise ConfigError(f"{path} is not a checkpoint of this llmgpbt version")
        # JSON has no tuples: trees and the random generator's state come back as lists
        state["population"] = [tuple(t) for t in state["population"]]
        version, internal, gauss = state["rng"]
        state["rng"] = (version, tuple(internal), gauss)
        return state

    def reopen(self, offsets: Mapping[str, int]) -> tuple[list[dict], dict[tuple, float]]:
        """Resume: cut the records and journal back to the checkpoint; return records and cache."""
        self._prepare_dir()
        names = [self.RECORDS_CSV, self.RECORDS_JSONL] + ([self.CACHE] if self.journal_enabled else [])
        for name in names:
            path = self.dir / name
            if not path.is_file() or path.stat().st_size < offsets[name]:
                raise ConfigError(f"cannot resume: {path} is missing or shorter than at the checkpoint")
            with open(path, "r+b") as fh:
                fh.truncate(offsets[name])
        records = []
        with open(self.dir / self.RECORDS_JSONL) as fh:
            for line in fh:
                records.append(json.loads(line))
        cache: dict[tuple, float] = {}
        if self.journal_enabled:
            with open(self.dir / self.CACHE) as fh:
                for line in fh:
                    fit, _, tree = line.rstrip("\n").partition("\t")
                    cache[tuple(tree.split(" "))] = float(fit)
        self._csv = open(self.dir / self.RECORDS_CSV, "a", newline="")
        self._writer = csv.writer(self._csv)
        self._jsonl = open(self.dir / self.RECORDS_JSONL, "a")
        if self.journal_enabled:
            self._cache = open(self.dir / self.CACHE, "a")
        return records, cache

    # -- writing
    def record(self, rec: Mapping[str, Any]) -> None:
        self._writer.writerow([repr(rec[k]) if isinstance(rec[k], float) else rec[k] for k in RECORD_FIELDS])
        self._csv.flush()
        self._jsonl.write(json.dumps(rec) + "\n")
        self._jsonl.flush()

    def journal(self, entries: Iterable[tuple[tuple, float]]) -> None:
        if self._cache is not None:
            self._cache.write("".join(f"{fit!r}\t{' '.join(tree)}\n" for tree, fit in entries))

    def checkpoint(self, state: dict) -> None:
        """Flush everything and write ``state`` (plus the file offsets) atomically."""
        offsets = {}
        for name, fh in ((self.RECORDS_CSV, self._csv), (self.RECORDS_JSONL, self._jsonl), (self.CACHE, self._cache)):
            if fh is not None:
                fh.flush()
                os.fsync(fh.fileno())
                offsets[name] = fh.tell()
        state = dict(state, version=CHECKPOINT_VERSION, offsets=offsets)
        # plain JSON, not pickle: a run folder can be shared and resumed without trusting code in it
        atomic_write(self.dir / self.CHECKPOINT, json.dumps(state).encode())

    def finish(self, population: Sequence[tuple], fitness: Sequence[float], summary: Mapping[str, Any],
               records: Sequence[Mapping[str, Any]], title: str = "") -> None:
        pop = [{"tree": " ".join(t), "fitness": f} for t, f in zip(population, fitness)]
        atomic_write(self.dir / self.POPULATION, _json_bytes(pop))
        atomic_write(self.dir / self.SUMMARY, _json_bytes(dict(summary)))
        plot_curve(records, self.dir / self.CURVE, title)

    def close(self) -> None:
        for fh in (self._csv, self._jsonl, self._cache):
            if fh is not None and not fh.closed:
                fh.close()


def plot_curve(records: Sequence[Mapping[str, Any]], path: "str | os.PathLike[str]", title: str = "") -> None:
    """Best fitness against cumulative episodes, as a PNG (matplotlib, Agg canvas)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    xs = [r["episodes"] for r in records]
    ys = [r["best_fitness"] for r in records]
    ax.step(xs, ys, where="post", lw=1.5)
    ax.set_xlabel("episodes")
    ax.set_ylabel("best fitness")
    if ys and min(ys) < -100 and max(ys) > -100:
        ax.set_ylim(max(min(ys), -100.0) - 5, max(ys) + 2)  # the interesting part; early trees score < -700
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    atomic_write(Path(path), buf.getvalue())
