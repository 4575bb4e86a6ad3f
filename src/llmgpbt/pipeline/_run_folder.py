"""The run folder of ``plan``: what it holds, written atomically, locked for the run's lifetime.

Files: ``settings.json`` (what the run was started with, compared on
resume), ``transcript.json`` (the LLM conversation, written by the
recording provider), ``candidates.json`` (every LLM tree with its fitness
and problems, and the counts), ``initial_population.csv``, ``curve.csv`` and
``curve.png`` (best fitness against episodes), the best tree as
``best.txt`` (compact), ``best_functional.txt``, ``best.png``, ``best.svg``
and ``best.xml`` (BehaviorTree.CPP), ``summary.json``; the search's own
records and checkpoints in ``gp/``.
"""

from __future__ import annotations

import csv
import io
import json
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .._errors import ConfigError
from .._io import atomic_write, read_json_object, write_json
from .._lock import FolderLock
from .._plot import curve_png
from ..bt import from_tokens, to_compact, to_functional
from ..gp import differences

__all__ = ["OUTPUTS", "RunFolder", "setting_differences"]

#: the files of a plan run folder besides settings.json and the search's gp/ folder
OUTPUTS = ("transcript.json", "candidates.json", "initial_population.csv", "curve.csv", "curve.png", "best.txt",
           "best_functional.txt", "best.png", "best.svg", "best.xml", "summary.json")

#: settings that do not change a run's result: they may differ on resume
_FREE = frozenset({"workers", "checkpoint_every", "started", "quiet"})


def setting_differences(saved: Any, now: Any) -> list[str]:
    """Every setting that changes a run's result and differs: ``"config.seed: 0 in the run, 1 now"``."""
    return differences(_fixed(saved), _fixed(now))


def _fixed(settings: Any) -> Any:
    """``settings`` without those that do not change a run's result (they may differ on resume)."""
    if isinstance(settings, Mapping):
        return {k: _fixed(v) for k, v in settings.items() if k not in _FREE}
    return settings


def _csv(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


class RunFolder:
    """One plan run's folder: ``open()`` checks and locks it, the ``write_*`` methods fill it, ``close()`` unlocks.

    ``resume``: the folder must hold a run started with the same settings;
    ``force``: an existing run there is overwritten; otherwise a folder
    holding a run is refused (so two seeds never silently share a folder).
    """

    def __init__(self, path: "str | Path", *, resume: bool = False, force: bool = False) -> None:
        self.path = Path(path)
        self.resume = resume
        self.force = force
        self._lock: FolderLock | None = None

    @property
    def gp_dir(self) -> Path:
        return self.path / "gp"

    @property
    def transcript(self) -> Path:
        return self.path / "transcript.json"

    def open(self, settings: Mapping[str, Any]) -> None:
        """Create and lock the folder, check it against ``settings`` (resume) or refuse to overwrite, record them."""
        if self.path.exists() and not self.path.is_dir():
            raise ConfigError(f"--out {str(self.path)!r} is a file: expected a folder (a new or existing one)")
        if self.resume and not (self.path / "settings.json").is_file():
            raise ConfigError(f"--resume: {str(self.path)!r} holds no run to continue (no settings.json); "
                              "leave out --resume to start one")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"cannot create the run folder {str(self.path)!r}: {exc.strerror or exc}") from None
        self._lock = FolderLock(self.path, "plan run")
        self._lock.acquire()
        try:
            started = self._check(settings)
            write_json(self.path / "settings.json", {**settings, "started": started})
        except BaseException:
            self.close()
            raise

    def _check(self, settings: Mapping[str, Any]) -> str:
        """Refuse what must not happen to the folder's run; returns the run's start time."""
        now_time = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        saved_path = self.path / "settings.json"
        if not saved_path.is_file():
            return now_time
        saved = read_json_object(saved_path)
        if not {"task", "world", "config"} <= set(saved):
            raise ConfigError(f"--out {str(self.path)!r} holds something else than a plan run (its settings.json "
                              "is not a plan's): use another folder")
        if self.resume:
            diff = setting_differences(saved, json.loads(json.dumps(dict(settings), default=str)))
            if diff:
                raise ConfigError(f"cannot resume {str(self.path)!r}: the run was started with other settings: "
                                  + "; ".join(diff))
            return str(saved.get("started", now_time))
        if not self.force:
            raise ConfigError(f"--out {str(self.path)!r} holds a run (started {saved.get('started', '?')}); pass "
                              "--force to overwrite it or --resume to continue it")
        self._remove_outputs()  # overwritten: nothing of the old run may be mistaken for the new one's
        return now_time

    def _remove_outputs(self) -> None:
        for name in OUTPUTS:
            try:
                (self.path / name).unlink()
            except FileNotFoundError:
                pass
            except OSError as exc:
                raise ConfigError(f"cannot remove {str(self.path / name)!r}: {exc.strerror or exc}") from None

    def close(self) -> None:
        lock, self._lock = self._lock, None
        if lock is not None:
            lock.release()

    # ------------------------------------------------------------------ contents
    def write_candidates(self, stats: Mapping[str, Any], counts: Mapping[str, int], accepted: Sequence[Any],
                         rejected: Sequence[Any]) -> None:
        write_json(self.path / "candidates.json", {"counts": dict(counts), "stats": dict(stats),
                                                   "accepted": [t.to_dict() for t in accepted],
                                                   "rejected": [t.to_dict() for t in rejected]})

    def write_initial(self, trees: Sequence[Sequence[str]], sources: Sequence[str],
                      fitness: Sequence[float]) -> None:
        rows = ([" ".join(t), s, f] for t, s, f in zip(trees, sources, fitness))
        atomic_write(self.path / "initial_population.csv", _csv(["tree", "source", "fitness"], rows))

    def write_curve(self, curve: Sequence[tuple[int, float]], *, marker: int | None, title: str) -> None:
        rows = ([g, e, b] for g, (e, b) in enumerate(curve))
        atomic_write(self.path / "curve.csv", _csv(["generation", "episodes", "best_fitness"], rows))
        atomic_write(self.path / "curve.png", _curve_png(curve, marker, title))

    def write_best(self, tokens: Sequence[str], catalogue: Any) -> None:
        from ..export import render_tree_png, render_tree_svg, to_btcpp_xml

        node = from_tokens(tuple(tokens))
        atomic_write(self.path / "best.txt", to_compact(node) + "\n")
        atomic_write(self.path / "best_functional.txt", to_functional(node) + "\n")
        atomic_write(self.path / "best.png", render_tree_png(node))
        atomic_write(self.path / "best.svg", render_tree_svg(node))
        atomic_write(self.path / "best.xml", to_btcpp_xml(node, catalogue))

    def write_summary(self, summary: Mapping[str, Any]) -> None:
        write_json(self.path / "summary.json", dict(summary))


def _curve_png(curve: Sequence[tuple[int, float]], marker: int | None, title: str) -> bytes:
    return curve_png([e for e, _ in curve], [b for _, b in curve], title=title, marker=marker,
                     marker_label="end of LLM filter", xlabel="episodes (filter included)")
