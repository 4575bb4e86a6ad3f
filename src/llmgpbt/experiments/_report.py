"""Figures, CSV and the Markdown report of an experiment."""

from __future__ import annotations

import csv
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from ._stats import Curve, episodes_to_reach, mann_whitney, mean_curve, summarise_arm
from ._suite import Experiment

__all__ = ["write_report", "reach_threshold"]

#: fitness "near the optimum" per scenario (the optimum of scenario 1 is about -15.0)
_REACH = {1: -15.5, 2: -25.0, 3: -60.0}


#: fitness above which the best tree does the task (scenario 1: an incomplete tree costs over 250)
_WORKING = {1: -20.0, 2: -50.0, 3: -150.0}


def reach_threshold(scenario: int) -> float:
    return _REACH.get(scenario, -20.0)


def working_threshold(scenario: int) -> float:
    return _WORKING.get(scenario, -50.0)


#: episodes of the independent re-evaluation of each run's best tree
CHECK_EPISODES = 100


def check_best(result: dict, episodes: int = CHECK_EPISODES) -> tuple[float, float]:
    """(mean fitness, completion rate) of the run's best tree over fresh episodes.

    A run's own best fitness is one episode (the benchmark's rule); in a
    stochastic profile it is the luckiest of many, so the report also
    re-evaluates the best tree on ``episodes`` new episodes.
    """
    spec = result["spec"]
    return _check(spec.get("world", "office"), spec["scenario"], spec["profile"], spec["seed"],
                  result["best_tree"], episodes)


@lru_cache(maxsize=None)  # a run appears in several panels and experiments: check it once
def _check(world_name: str, scenario: int, profile: str, seed: int, tree: str, episodes: int) -> tuple[float, float]:
    from ..fitness import Evaluator
    from ..world import make_world

    world = make_world(world_name, scenario=scenario, profile=profile)
    res = Evaluator(world, episodes=episodes)(tuple(tree.split()), np.random.default_rng([seed, 2024]))
    return res.fitness, res.completed_rate


def _curve(result: dict) -> Curve:
    pts = result["curve"]
    return Curve(tuple(int(p[0]) for p in pts), tuple(float(p[1]) for p in pts))


def _fmt(x: float | None, digits: int = 0) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:,.{digits}f}"


def _plot(path: Path, title: str, arms: list[tuple[str, list[Curve]]], threshold: float) -> None:
    """Mean best fitness against episodes with an IQR band: the whole run, and a zoom near the optimum."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (full, zoom) = plt.subplots(2, 1, figsize=(7, 7), dpi=120, sharex=True,
                                     gridspec_kw={"height_ratios": [1, 1.3]})
    lows = []
    for label, curves in arms:
        grid, mean, low, high = mean_curve(curves)
        for ax in (full, zoom):
            (line,) = ax.plot(grid, mean, label=f"{label} (n={len(curves)})")
            ax.fill_between(grid, low, high, color=line.get_color(), alpha=0.2, linewidth=0)
        lows.append(float(np.nanmin(mean)))
    for ax in (full, zoom):
        ax.axhline(threshold, color="grey", linestyle=":", linewidth=1, label=f"threshold {threshold}")
        ax.grid(alpha=0.3)
    # the whole run, but not the -1000s of the first random trees; then the last few fitness points
    full.set_ylim(max(min(lows) - 10, -1000), threshold + 0.15 * (abs(threshold) + 10))
    zoom.set_ylim(threshold - max(10.0, 0.6 * abs(threshold)), threshold + max(1.0, 0.05 * abs(threshold)))
    full.set_title(title)
    full.set_ylabel("best fitness")
    zoom.set_ylabel("best fitness (near the optimum)")
    zoom.set_xlabel("episodes (simulations, filter included); mean over runs, band: IQR")
    zoom.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_report(exp: Experiment, arm_results: dict[str, list[dict]], out: Path) -> Path:
    """Write ``out/<exp>/``: one PNG per panel, curves.csv, summary.csv, report.md; returns report.md."""
    d = out / exp.name
    d.mkdir(parents=True, exist_ok=True)
    lines = [f"# {exp.name}: {exp.title}", ""]
    with open(d / "curves.csv", "w", newline="") as fh, open(d / "summary.csv", "w", newline="") as sh:
        cw = csv.writer(fh)
        cw.writerow(["panel", "arm", "seed", "generation", "episodes", "best_fitness"])
        sw = csv.writer(sh)
        sw.writerow(["panel", "arm", "runs", "final_mean", "final_sd", "success_rate", "reach_threshold",
                     "reach_median", "reach_q1", "reach_q3", "never_reached", "episodes_mean", "U_vs_first", "p_vs_first",
                     "check_fitness", "check_completed"])
        for p_index, (panel, arms) in enumerate(exp.panels):
            scenario = arms[0].spec.scenario
            threshold = reach_threshold(scenario)
            working = working_threshold(scenario)
            lines += [f"## {panel}", "", f"![{panel}]({exp.name}-{p_index + 1}.png)", "",
                      f"Threshold near the optimum: {threshold} (scenario {scenario}); success = the run's best "
                      f"tree completes the task and reaches the threshold.  A first working tree: the first "
                      f"best fitness >= {working} (the task is done).", "",
                      f"Best tree re-evaluated: the mean over runs of its fitness and completion rate on "
                      f"{CHECK_EPISODES} fresh episodes (in stochastic profiles a run's own best is one lucky episode).", "",
                      "| arm | runs | final best (mean ± sd) | success | episodes to a first working tree: median (never) | episodes to threshold: median [IQR] | never | episodes per run | best tree re-evaluated: fitness, completed | Mann-Whitney vs first arm |",
                      "|---|---|---|---|---|---|---|---|---|---|"]
            plotted = []
            first_finals: list[float] | None = None
            for arm in arms:
                results = arm_results[f"{panel}/{arm.label}"]
                curves = [_curve(r) for r in results]
                finals = [r["final_best"] for r in results]
                reach = [episodes_to_reach(c, threshold) for c in curves]
                success = [bool(r.get("completed")) and r["final_best"] >= threshold for r in results]
                s = summarise_arm(finals, success, reach, [r["episodes"] for r in results])
                if first_finals is None:
                    first_finals, u, pval = finals, math.nan, math.nan
                    test = "-"
                else:
                    u, pval = mann_whitney(finals, first_finals)
                    test = f"U={_fmt(u, 1)}, p={pval:.3g}" if not math.isnan(pval) else "-"
                reach_txt = "-" if s.reach_median is None else f"{_fmt(s.reach_median)} [{_fmt(s.reach_q1)}, {_fmt(s.reach_q3)}]"
                works = [episodes_to_reach(c, working) for c in curves]
                found = sorted(w for w in works if w is not None)
                work_txt = (f"{_fmt(float(np.median(found)))}" if found else "-") + f" ({works.count(None)})"
                checks = [check_best(r) for r in results]
                check_fit = sum(c[0] for c in checks) / len(checks)
                check_done = sum(c[1] for c in checks) / len(checks)
                lines.append(f"| {arm.label} | {s.runs} | {s.final_mean:.2f} ± {s.final_sd:.2f} | {s.success_rate:.0%} | "
                             f"{work_txt} | {reach_txt} | {s.never_reached} | {_fmt(s.episodes_mean)} | "
                             f"{check_fit:.2f}, {check_done:.0%} | {test} |")
                sw.writerow([panel, arm.label, s.runs, s.final_mean, s.final_sd, s.success_rate, threshold,
                             s.reach_median, s.reach_q1, s.reach_q3, s.never_reached, s.episodes_mean, u, pval,
                             check_fit, check_done])
                for r, c in zip(results, curves):
                    # the best-so-far curve is a step function: its steps and its end say all of it
                    best = -math.inf
                    last = len(c.best) - 1
                    for g, (e, b) in enumerate(zip(c.episodes, c.best)):
                        if b > best or g == last:
                            best = max(best, b)
                            cw.writerow([panel, arm.label, r["spec"]["seed"], g, e, best])
                plotted.append((arm.label, curves))
            _plot(d / f"{exp.name}-{p_index + 1}.png", f"{exp.name}: {panel}", plotted, threshold)
            lines.append("")
    report = d / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
