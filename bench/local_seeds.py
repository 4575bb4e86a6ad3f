"""Paired runs: does the embedded model seed the search better than random trees?

For each seed, the README's main job (``llmgpbt plan`` with the embedded
model, its defaults) against the same search from random trees
(``llmgpbt evolve --budget`` equal to plan's, same population and seed).
Prints, per seed and as medians: episodes until the returned tree was first
evaluated, its re-evaluated fitness, whether it completes, and the time.

    python bench/local_seeds.py --seeds 0-4 [--llm-seconds 20]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time

TASK = "Take the cube to the place table and place it there."
BUDGET = "150000"


def _run(args: list[str]) -> tuple[dict, float]:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "llmgpbt", *args, "--json", "--quiet"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"llmgpbt {' '.join(args)} failed:\n{proc.stderr}")
    return json.loads(proc.stdout), time.perf_counter() - t0


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4")
    ap.add_argument("--llm-seconds", default=None, help="the plan's LLM phase (default: plan's own default)")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in _seeds(args.seeds):
            extra = ["--llm-seconds", args.llm_seconds] if args.llm_seconds else []
            llm, t_llm = _run(["plan", TASK, "--seed", str(seed), "--provider", "local", "--out", f"{tmp}/p{seed}",
                               *extra])
            rnd, t_rnd = _run(["evolve", "--seed", str(seed), "--budget", BUDGET, "--population", "30"])
            for arm, res, secs in (("embedded model", llm, t_llm), ("random trees", rnd, t_rnd)):
                ree = res["reevaluated"]
                rows.append((arm, seed, res["episodes_to_best"], ree["fitness_mean"], ree["completed_rate"], secs,
                             res.get("llm", {}).get("accepted", 0)))
                print(f"{arm:15} seed {seed}: to best {res['episodes_to_best']:7d} episodes, "
                      f"fitness {ree['fitness_mean']:9.3f}, completed {ree['completed_rate']:.0%}, {secs:5.1f} s",
                      flush=True)
    for arm in ("embedded model", "random trees"):
        mine = [r for r in rows if r[0] == arm]
        print(f"median {arm:15}: to best {statistics.median(r[2] for r in mine):9.0f} episodes, "
              f"fitness {statistics.median(r[3] for r in mine):9.3f}, completing runs "
              f"{sum(r[4] == 1.0 for r in mine)}/{len(mine)}, time {statistics.median(r[5] for r in mine):.1f} s")


if __name__ == "__main__":
    main()
