"""The compact table of docs/results.md's exp4 section, from an exp4 report's summary.csv (and runs.csv beside it).

    python bench/exp4_table.py results-out/exp4/exp4/summary.csv
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

from refine import _median_reached  # bench/refine.py: the one home of the median


def _num(text: str, digits: int = 0) -> str:
    if text in ("", "nan", "None"):
        return "-"
    return f"{float(text):,.{digits}f}"


def _median_all(values: list[str]) -> str:
    """The issue's median over every run, as bench/refine.py counts it (never reached: infinitely many)."""
    return _median_reached([None if v in ("", "None", "nan") else float(v) for v in values])


def main(path: str) -> None:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    per_run: dict[tuple[str, str], list[str]] = {}
    with open(Path(path).with_name("runs.csv"), newline="") as fh:
        for r in csv.DictReader(fh):
            per_run.setdefault((r["panel"], r["arm"]), []).append(r["episodes_to_threshold"])
    print("| case | arm | runs | reached the threshold (runs) | episodes to it: median of all runs (never = ∞) | "
          "median of the runs that reached it | episodes to the paper's threshold: median | returned tree on 1000 "
          "fresh episodes: mean, completed | episodes per run |")
    print("|---|---|---|---|---|---|---|---|---|")
    last = None
    for r in rows:
        case = "" if r["panel"] == last else f"{r['panel']} (>= {r['threshold']}; paper {r['paper_threshold']})"
        last = r["panel"]
        runs = int(r["runs"])
        reached = runs - int(r["never_reached"])
        print(f"| {case} | {r['arm']} | {runs} | {reached} of {runs} | {_median_all(per_run[(r['panel'], r['arm'])])} | "
              f"{_num(r['reach_median'])} | "
              f"{_num(r['paper_reach_median'])} | {_num(r['reeval_mean'], 2)}, {float(r['reeval_completed']):.1%} | "
              f"{_num(r['episodes_mean'])} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results-out/exp4/exp4/summary.csv")
