"""Run experiments end to end: specs -> runs (resumable, parallel) -> reports."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Callable, Iterator, Sequence

from .._errors import ConfigError
from .._io import atomic_write
from .._lock import run_lock
from ._beyond import write_beyond_report
from ._report import write_report
from ._run import check_spec
from ._runner import run_all
from ._suite import EXP4_CASES, Experiment, RunSpec, build_experiment, expand_names

__all__ = ["run_experiments"]

#: the report writer of each kind of experiment
_WRITERS = {"paper": write_report, "beyond": write_beyond_report}


def _arm_results(exp: Experiment, results: dict[str, dict], runs: int, first_seed: int) -> dict[str, list[dict]]:
    return {f"{panel}/{arm.label}": [results[s.key()] for s in arm.runs(runs, first_seed)]
            for panel, arms in exp.panels for arm in arms}


def _folder(path: Path, what: str) -> Path:
    """``path`` as a folder, made if missing; a file there is a clear error."""
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{what} {str(path)!r} is a file: expected a folder (a new or existing one)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot make the {what} folder {str(path)!r}: {exc.strerror or exc}") from None
    return path


def check_inputs(specs: Sequence[RunSpec]) -> None:
    """Every run's settings valid and every recorded-answers file it replays there (before any run starts)."""
    for spec in {s.key(): s for s in specs}.values():
        check_spec(spec)
    wanted = {s.responses.format(scenario=s.scenario, prompt=s.prompt) for s in specs
              if s.method == "llm-gp-bt" and s.provider == "replay" and s.responses}
    missing = sorted(m for m in wanted if not Path(m).is_file())
    if missing:
        raise ConfigError(f"--responses: no such file {missing[0]!r}" + (f" (and {len(missing) - 1} more)"
                                                                         if len(missing) > 1 else ""))
    if any(s.method == "llm-gp-bt" and s.provider == "replay" and not s.responses for s in specs):
        raise ConfigError("the replay provider needs --responses FILE (recorded answers; may contain {scenario} "
                          "and {prompt})")


@contextlib.contextmanager
def _locked(out: Path, runs_dir: Path) -> Iterator[None]:
    """The output folder and the runs folder made and locked for the suite's lifetime (a second suite is refused)."""
    with contextlib.ExitStack() as stack:
        stack.enter_context(run_lock(_folder(out, "output"), what="experiment suite"))
        inside = runs_dir.resolve() == out.resolve() or out.resolve() in runs_dir.resolve().parents
        _folder(runs_dir, "runs")
        if not inside:  # runs shared with other suites: one suite at a time runs them
            stack.enter_context(run_lock(runs_dir, what="experiment suite"))
        yield


def _write_index(out: Path) -> None:
    reports = sorted(out.glob("*/report.md"))
    index = ["# Experiments", ""] + [f"* [{p.parent.name}]({p.parent.name}/report.md)" for p in reports]
    atomic_write(out / "README.md", "\n".join(index) + "\n")


def run_experiments(names: Sequence[str], base: RunSpec, *, runs: int = 10, out: Path, workers: int = 1,
                    ray_address: str | None = None, log: Callable[[str], None] | None = None,
                    runs_dir: Path | None = None,
                    cases: "tuple[tuple[int, str, str], ...]" = EXP4_CASES) -> list[Path]:
    """Run every arm of the named experiments (``all`` = exp1-3) ``runs`` times; write the reports.

    Runs are stored under ``runs_dir/<key>`` (default ``out/runs``); a run
    shared by two experiments or two reports (e.g. GP-BT deterministic, or
    the GP-BT arms of both prompt variants with one ``runs_dir``) is run
    once.  ``cases`` selects exp4's cases (scenario, profile, start).  The
    output folder (and ``runs_dir``) is locked while the suite runs: a second
    suite into the same folder is refused.  Returns the report paths.
    """
    exps = [build_experiment(n, base, cases) for n in expand_names(list(names))]
    specs = [s for e in exps for _, arms in e.panels for arm in arms for s in arm.runs(runs, base.seed)]
    kwargs = {"log": log} if log else {}
    check_inputs(specs)
    runs_dir = runs_dir or out / "runs"
    with _locked(out, runs_dir):
        results = run_all(specs, runs_dir, workers=workers, ray_address=ray_address, **kwargs)
        reports = [_WRITERS[e.kind](e, _arm_results(e, results, runs, base.seed), out) for e in exps]
        _write_index(out)
    return reports
