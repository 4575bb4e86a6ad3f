"""Summarise the runs of bench/gp_baseline.sh as the Markdown table of docs/gp-baseline.md.

    python bench/gp_baseline.py runs/baseline
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path


def first_episodes(records: list[dict], level: float) -> int | None:
    return next((r["episodes"] for r in records if r["best_fitness"] >= level), None)


def main(root: str) -> int:
    rows = []
    for d in sorted(Path(root).glob("s*-seed*")):
        if not d.is_dir() or not (d / "summary.json").exists():
            continue
        summary = json.loads((d / "summary.json").read_text())
        records = [json.loads(x) for x in (d / "records.jsonl").read_text().splitlines()]
        scenario, seed = d.name[1], int(d.name.split("seed")[1])
        rows.append((int(scenario), seed, summary, records))
    rows.sort(key=lambda r: (r[0], r[1]))
    print("| scenario | seed | final best | episodes to -20 | episodes to -15.5 | optimum (>= -15.1) | "
          "generations | episodes | seconds |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scenario, seed, s, recs in rows:
        e20, e155 = first_episodes(recs, -20.0), first_episodes(recs, -15.5)
        opt = "yes" if s["best_fitness"] >= -15.1 else "no"
        print(f"| {scenario} | {seed} | {s['best_fitness']:.3f} | {e20 if e20 is not None else '-'} | "
              f"{e155 if e155 is not None else '-'} | {opt} | {s['generations']} | {s['episodes']} | "
              f"{s['seconds']:.1f} |")
    for scenario in (1, 2):
        sel = [r for r in rows if r[0] == scenario]
        if not sel:
            continue
        eps = [r[2]["episodes"] for r in sel]
        at3000 = [next(x["episodes"] for x in r[3] if x["generation"] == 3000) for r in sel if len(r[3]) > 3000]
        per_gen = [r[2]["episodes"] / max(1, r[2]["generations"]) for r in sel]
        print(f"\nscenario {scenario}: {len(sel)} runs; episodes at 8000 min {min(eps)} median "
              f"{statistics.median(eps):.0f} max {max(eps)}; at generation 3000 min {min(at3000, default=0)} "
              f"max {max(at3000, default=0)}; new episodes per generation {statistics.mean(per_gen):.1f}; "
              f"optimum in {sum(r[2]['best_fitness'] >= -15.1 for r in sel)}; "
              f"seconds median {statistics.median(r[2]['seconds'] for r in sel):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "runs/baseline"))
