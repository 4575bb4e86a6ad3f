"""Figures, CSV and the Markdown report of the paper's experiments (exp1-3)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from .._io import atomic_write
from ._check import reevaluate
from ._figures import plot_arms
from ._stats import Curve, episodes_to_reach, mann_whitney, summarise_arm
from ._suite import Arm, Experiment

__all__ = ["write_report", "reach_threshold", "working_threshold", "check_best", "CHECK_EPISODES",
           "csv_text", "curve_of", "curve_rows", "fmt"]

#: fitness "near the optimum" per scenario (the optimum of scenario 1 is about -15.0)
_REACH = {1: -15.5, 2: -25.0, 3: -60.0}


#: fitness above which the best tree does the task (scenario 1: an incomplete tree costs over 250)
_WORKING = {1: -20.0, 2: -50.0, 3: -150.0}

CURVE_HEADER = ["panel", "arm", "seed", "generation", "episodes", "best_fitness"]
SUMMARY_HEADER = ["panel", "arm", "runs", "final_mean", "final_sd", "success_rate", "reach_threshold",
                  "reach_median", "reach_q1", "reach_q3", "never_reached", "episodes_mean", "U_vs_first", "p_vs_first",
                  "check_fitness", "check_completed"]


def reach_threshold(scenario: int) -> float:
    return _REACH.get(scenario, -20.0)


def working_threshold(scenario: int) -> float:
    return _WORKING.get(scenario, -50.0)


#: episodes of the independent re-evaluation of each run's best tree
CHECK_EPISODES = 100


def check_best(result: dict, episodes: int = CHECK_EPISODES) -> tuple[float, float]:
    """(mean fitness, completion rate) of the run's best tree over ``episodes`` fresh episodes."""
    r = reevaluate(result, episodes)
    return r.fitness_mean, r.completed_rate


def curve_of(result: dict) -> Curve:
    """A run's best fitness against episodes, from its stored result."""
    pts = result["curve"]
    return Curve(tuple(int(p[0]) for p in pts), tuple(float(p[1]) for p in pts))


def fmt(x: float | None, digits: int = 0) -> str:
    """A figure for a table: thousands separated, ``-`` for none."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:,.{digits}f}"


def csv_text(header: Sequence[str], rows: Iterable[Sequence]) -> str:
    """CSV text of ``rows`` under ``header`` (written with :func:`llmgpbt._io.atomic_write`)."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def curve_rows(panel: str, label: str, results: Sequence[dict], curves: Sequence[Curve]) -> list[list]:
    """curves.csv rows: the best-so-far curve is a step function, its steps and its end say all of it."""
    rows = []
    for r, c in zip(results, curves):
        best = -math.inf
        last = len(c.best) - 1
        for g, (e, b) in enumerate(zip(c.episodes, c.best)):
            if b > best or g == last:
                best = max(best, b)
                rows.append([panel, label, r["spec"]["seed"], g, e, best])
    return rows


def _panel_head(exp: Experiment, panel: str, p_index: int, scenario: int) -> list[str]:
    threshold, working = reach_threshold(scenario), working_threshold(scenario)
    return [f"## {panel}", "", f"![{panel}]({exp.name}-{p_index + 1}.png)", "",
            f"Threshold near the optimum: {threshold} (scenario {scenario}); success = the run's best "
            f"tree completes the task and reaches the threshold.  A first working tree: the first "
            f"best fitness >= {working} (the task is done).", "",
            f"Best tree re-evaluated: the mean over runs of its fitness and completion rate on "
            f"{CHECK_EPISODES} fresh episodes (in stochastic profiles a run's own best is one lucky episode).", "",
            "| arm | runs | final best (mean ± sd) | success | episodes to a first working tree: median (never) | episodes to threshold: median [IQR] | never | episodes per run | best tree re-evaluated: fitness, completed | Mann-Whitney vs first arm |",
            "|---|---|---|---|---|---|---|---|---|---|"]


def _arm_row(panel: str, arm: Arm, results: list[dict], curves: list[Curve], first: list[float] | None):
    """(table line, summary.csv row, final best values) of one arm."""
    scenario = arm.spec.scenario
    threshold = reach_threshold(scenario)
    finals = [r["final_best"] for r in results]
    reach = [episodes_to_reach(c, threshold) for c in curves]
    success = [bool(r.get("completed")) and r["final_best"] >= threshold for r in results]
    s = summarise_arm(finals, success, reach, [r["episodes"] for r in results])
    u, pval = (math.nan, math.nan) if first is None else mann_whitney(finals, first)
    test = f"U={fmt(u, 1)}, p={pval:.3g}" if not math.isnan(pval) else "-"
    reach_txt = "-" if s.reach_median is None else f"{fmt(s.reach_median)} [{fmt(s.reach_q1)}, {fmt(s.reach_q3)}]"
    works = [episodes_to_reach(c, working_threshold(scenario)) for c in curves]
    found = sorted(w for w in works if w is not None)
    work_txt = (f"{fmt(float(np.median(found)))}" if found else "-") + f" ({works.count(None)})"
    checks = [check_best(r) for r in results]
    check_fit = sum(c[0] for c in checks) / len(checks)
    check_done = sum(c[1] for c in checks) / len(checks)
    line = (f"| {arm.label} | {s.runs} | {s.final_mean:.2f} ± {s.final_sd:.2f} | {s.success_rate:.0%} | "
            f"{work_txt} | {reach_txt} | {s.never_reached} | {fmt(s.episodes_mean)} | "
            f"{check_fit:.2f}, {check_done:.0%} | {test} |")
    row = [panel, arm.label, s.runs, s.final_mean, s.final_sd, s.success_rate, threshold, s.reach_median, s.reach_q1,
           s.reach_q3, s.never_reached, s.episodes_mean, u, pval, check_fit, check_done]
    return line, row, finals


def write_report(exp: Experiment, arm_results: dict[str, list[dict]], out: Path) -> Path:
    """Write ``out/<exp>/``: one PNG per panel, curves.csv, summary.csv, report.md; returns report.md."""
    d = out / exp.name
    d.mkdir(parents=True, exist_ok=True)
    lines = [f"# {exp.name}: {exp.title}", ""]
    curve_csv: list[list] = []
    summary_csv: list[list] = []
    for p_index, (panel, arms) in enumerate(exp.panels):
        scenario = arms[0].spec.scenario
        lines += _panel_head(exp, panel, p_index, scenario)
        plotted = []
        first: list[float] | None = None
        for arm in arms:
            results = arm_results[f"{panel}/{arm.label}"]
            curves = [curve_of(r) for r in results]
            line, row, finals = _arm_row(panel, arm, results, curves, first)
            first = finals if first is None else first
            lines.append(line)
            summary_csv.append(row)
            curve_csv += curve_rows(panel, arm.label, results, curves)
            plotted.append((arm.label, curves))
        plot_arms(d / f"{exp.name}-{p_index + 1}.png", f"{exp.name}: {panel}", plotted, reach_threshold(scenario))
        lines.append("")
    atomic_write(d / "curves.csv", csv_text(CURVE_HEADER, curve_csv))
    atomic_write(d / "summary.csv", csv_text(SUMMARY_HEADER, summary_csv))
    report = d / "report.md"
    atomic_write(report, "\n".join(lines) + "\n")
    return report
