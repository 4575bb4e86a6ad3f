"""Run experiments end to end: specs -> runs (resumable, parallel) -> reports."""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

from ._report import write_report
from ._runner import run_all
from ._suite import EXPERIMENTS, RunSpec, build_experiment

__all__ = ["run_experiments"]


def run_experiments(names: Sequence[str], base: RunSpec, *, runs: int = 10, out: Path, workers: int = 1,
                    ray_address: str | None = None, log: Callable[[str], None] | None = None,
                    runs_dir: Path | None = None) -> list[Path]:
    """Run every arm of the named experiments (``all`` = exp1-3) ``runs`` times; write the reports.

    Runs are stored under ``runs_dir/<key>`` (default ``out/runs``); a run
    shared by two experiments or two reports (e.g. GP-BT deterministic, or
    the GP-BT arms of both prompt variants with one ``runs_dir``) is run
    once.  Returns the report paths.
    """
    if "all" in names:
        names = EXPERIMENTS
    exps = [build_experiment(n, base) for n in names]
    specs = [s for e in exps for _, arms in e.panels for arm in arms for s in arm.runs(runs, base.seed)]
    kwargs = {"log": log} if log else {}
    results = run_all(specs, runs_dir or out / "runs", workers=workers, ray_address=ray_address, **kwargs)
    reports = []
    for e in exps:
        arm_results = {
            f"{panel}/{arm.label}": [results[s.key()] for s in arm.runs(runs, base.seed)]
            for panel, arms in e.panels
            for arm in arms
        }
        reports.append(write_report(e, arm_results, out))
    index = ["# Experiments", ""] + [f"* [{p.parent.name}]({p.parent.name}/report.md)" for p in reports]
    (out / "README.md").write_text("\n".join(index) + "\n")
    return reports
