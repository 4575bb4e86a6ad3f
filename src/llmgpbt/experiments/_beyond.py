"""The report of exp4 (beyond the paper): episodes to near-optimal trees and the returned trees re-evaluated."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .._io import atomic_write
from ._check import Reevaluation, reevaluate
from ._figures import plot_arms
from ._report import CURVE_HEADER, csv_text, curve_of, curve_rows, fmt, reach_threshold
from ._stats import Curve, episodes_to_reach, mann_whitney
from ._suite import Arm, Experiment

__all__ = ["write_beyond_report", "near_optimum", "REEVALUATE_EPISODES"]

#: fitness near the optimum per scenario: the optimum of scenario 1 is about -15.0, the best known S2 tree -20.5
_NEAR = {1: -15.11, 2: -21.5}

#: fresh episodes on which exp4 re-evaluates every returned tree
REEVALUATE_EPISODES = 1000

SUMMARY_HEADER = ["panel", "arm", "runs", "threshold", "reach_median", "reach_q1", "reach_q3", "never_reached",
                  "paper_threshold", "paper_reach_median", "paper_never_reached", "final_mean", "final_sd",
                  "reeval_episodes", "reeval_mean", "reeval_sd_over_runs", "reeval_sd_episodes", "reeval_completed",
                  "episodes_mean", "U_reach_vs_first", "p_reach_vs_first", "U_reeval_vs_first", "p_reeval_vs_first"]
RUNS_HEADER = ["panel", "arm", "seed", "search", "method", "episodes", "episodes_to_threshold",
               "episodes_to_paper_threshold", "episodes_to_best", "final_best", "completed", "reeval_mean",
               "reeval_std", "reeval_completed", "best_tree"]


def near_optimum(scenario: int) -> float:
    """exp4's threshold: a fitness within a few hundredths of the best known tree (paper's for other scenarios)."""
    return _NEAR.get(scenario, reach_threshold(scenario))


@dataclass(frozen=True)
class _ArmStats:
    label: str
    results: tuple[dict, ...]
    curves: tuple[Curve, ...]
    reach: tuple[int | None, ...]
    paper_reach: tuple[int | None, ...]
    checks: tuple[Reevaluation, ...]

    @property
    def reach_sortable(self) -> list[float]:
        """Episodes to the threshold, a run that never got there counting as slower than every other."""
        return [math.inf if r is None else float(r) for r in self.reach]

    @property
    def reeval_means(self) -> list[float]:
        return [c.fitness_mean for c in self.checks]


def _arm_stats(arm: Arm, results: list[dict], episodes: int) -> _ArmStats:
    curves = tuple(curve_of(r) for r in results)
    scenario = arm.spec.scenario
    return _ArmStats(arm.label, tuple(results), curves,
                     tuple(episodes_to_reach(c, near_optimum(scenario)) for c in curves),
                     tuple(episodes_to_reach(c, reach_threshold(scenario)) for c in curves),
                     tuple(reevaluate(r, episodes) for r in results))


def _quartiles(reach: Sequence[int | None]) -> tuple[float | None, float | None, float | None]:
    got = [r for r in reach if r is not None]
    if not got:
        return None, None, None
    q1, q2, q3 = np.percentile(np.asarray(got, float), [25, 50, 75])
    return float(q1), float(q2), float(q3)


def _reach_text(reach: Sequence[int | None], iqr: bool = True) -> str:
    q1, q2, q3 = _quartiles(reach)
    never = sum(r is None for r in reach)
    if q2 is None:
        return f"- ({never})"
    return (f"{fmt(q2)} [{fmt(q1)}, {fmt(q3)}] ({never})" if iqr else f"{fmt(q2)} ({never})")


def _tests(a: _ArmStats, first: _ArmStats | None) -> tuple[float, float, float, float]:
    if first is None or first is a:
        return math.nan, math.nan, math.nan, math.nan
    u1, p1 = mann_whitney(a.reach_sortable, first.reach_sortable)
    u2, p2 = mann_whitney(a.reeval_means, first.reeval_means)
    return u1, p1, u2, p2


def _p(p: float) -> str:
    return "-" if math.isnan(p) else f"p = {p:.2g}"


def _arm_line(a: _ArmStats, first: _ArmStats | None, panel: str, scenario: int) -> tuple[str, list]:
    finals = [r["final_best"] for r in a.results]
    sd = float(np.std(finals, ddof=1)) if len(finals) > 1 else 0.0
    means = a.reeval_means
    over_runs = float(np.std(means, ddof=1)) if len(means) > 1 else 0.0
    sd_episodes = float(np.mean([c.fitness_std for c in a.checks]))
    done = float(np.mean([c.completed_rate for c in a.checks]))
    episodes = float(np.mean([r["episodes"] for r in a.results]))
    u1, p1, u2, p2 = _tests(a, first)
    line = (f"| {a.label} | {len(a.results)} | {_reach_text(a.reach)} | {_reach_text(a.paper_reach, iqr=False)} | "
            f"{np.mean(finals):.2f} ± {sd:.2f} | {np.mean(means):.2f} ± {over_runs:.2f} (episode sd {sd_episodes:.1f}), "
            f"{done:.1%} | {fmt(episodes)} | episodes {_p(p1)}; re-evaluated {_p(p2)} |")
    q1, q2, q3 = _quartiles(a.reach)
    row = [panel, a.label, len(a.results), near_optimum(scenario), q2, q1, q3, sum(r is None for r in a.reach),
           reach_threshold(scenario), _quartiles(a.paper_reach)[1], sum(r is None for r in a.paper_reach),
           float(np.mean(finals)), sd, a.checks[0].episodes, float(np.mean(means)), over_runs, sd_episodes, done,
           episodes, u1, p1, u2, p2]
    return line, row


def _run_rows(panel: str, a: _ArmStats) -> list[list]:
    return [[panel, a.label, r["spec"]["seed"], r["spec"].get("search", "paper"), r["spec"]["method"], r["episodes"],
             reach, paper, r.get("episodes_to_best"), r["final_best"], r.get("completed"), c.fitness_mean,
             c.fitness_std, c.completed_rate, r["best_tree"]]
            for r, reach, paper, c in zip(a.results, a.reach, a.paper_reach, a.checks)]


def _panel_head(exp: Experiment, panel: str, index: int, scenario: int, episodes: int) -> list[str]:
    return [f"## {panel}", "", f"![{panel}]({exp.name}-{index + 1}.png)", "",
            "| arm | runs | episodes to >= "
            f"{near_optimum(scenario)}: median [IQR] (never) | episodes to >= {reach_threshold(scenario)} (the paper's "
            f"threshold): median (never) | final best, own (mean ± sd) | returned tree on {episodes} fresh episodes: "
            "mean ± sd over runs, completed | episodes per run | Mann-Whitney vs first arm: episodes to threshold; "
            "re-evaluated fitness |",
            "|---|---|---|---|---|---|---|---|"]


_INTRO = ("Every arm of a panel starts from the same seeds.  Episodes count every simulation, the LLM filter's "
          "included; a run that never reaches a threshold counts as slower than every run that does (in the "
          "Mann-Whitney test) and is given in parentheses.  *Final best, own*: the fitness the run itself "
          "returned its tree with (one lucky episode in a stochastic profile for the paper's GP; a mean over the "
          "tree's episodes for refine).  *Returned tree re-evaluated*: that tree on fresh episodes.")


def write_beyond_report(exp: Experiment, arm_results: dict[str, list[dict]], out: Path,
                        episodes: int = REEVALUATE_EPISODES) -> Path:
    """Write ``out/<exp>/``: a log-axis PNG per panel, curves.csv, runs.csv, summary.csv, report.md."""
    d = out / exp.name
    d.mkdir(parents=True, exist_ok=True)
    lines = [f"# {exp.name}: {exp.title}", "", _INTRO, ""]
    tables: dict[str, list[list]] = {"curves": [], "runs": [], "summary": []}
    for index, (panel, arms) in enumerate(exp.panels):
        scenario = arms[0].spec.scenario
        lines += _panel_head(exp, panel, index, scenario, episodes)
        stats = [_arm_stats(arm, arm_results[f"{panel}/{arm.label}"], episodes) for arm in arms]
        for a in stats:
            line, row = _arm_line(a, stats[0], panel, scenario)
            lines.append(line)
            tables["summary"].append(row)
            tables["runs"] += _run_rows(panel, a)
            tables["curves"] += curve_rows(panel, a.label, a.results, a.curves)
        plot_arms(d / f"{exp.name}-{index + 1}.png", f"{exp.name}: {panel}", [(a.label, a.curves) for a in stats],
                  near_optimum(scenario), log=True, thresholds=(reach_threshold(scenario),))
        lines.append("")
    for name, header in (("curves", CURVE_HEADER), ("runs", RUNS_HEADER), ("summary", SUMMARY_HEADER)):
        atomic_write(d / f"{name}.csv", csv_text(header, tables[name]))
    report = d / "report.md"
    atomic_write(report, "\n".join(lines) + "\n")
    return report
