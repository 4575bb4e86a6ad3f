"""Time the office simulator: evaluations per second and microseconds per evaluation.

    python bench/simulator.py [--seconds 1.0] [--profile deterministic] [--json] [--no-python]

Workloads: the scenario-1 example tree, a scenario-2 example tree and a mix
of random valid trees (scenario 1 and 2 skill sets, 10-40 nodes, like GP
offspring).  Paths, for the compiled engine ("c") and the Python reference
("python"):

* ``evaluator``  - the full path, ``Evaluator(world)(tokens, rng)`` (seed draw,
  encode, simulation, result objects, fitness);
* ``run_seeded`` - ``OfficeWorld.run_seeded(tokens, seed)`` (encode, simulation, result objects);
* ``raw``        - ``_fast.run(codes, ...)`` on pre-encoded codes (C only: the compiled work plus the call).

Each figure is the best of 5 rounds (the machine may be shared); the median
wall-clock figure and the process CPU time per evaluation are reported too.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from llmgpbt.bt import CLOSE, FALLBACK, SEQUENCE, is_valid_tokens, tokenize_compact  # noqa: E402
from llmgpbt.fitness import Evaluator  # noqa: E402
from llmgpbt.world.office import OfficeWorld  # noqa: E402
from llmgpbt.world.office._codes import encode  # noqa: E402

try:
    from llmgpbt.world.office import _fast  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover
    _fast = None

S1_TREE = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"
S2_TREE = ("f( task_done? s( localise f( have_block? s( tuck up f( table0_visited? s( move_pick0 down pick ) ) "
           "f( have_block? table1_visited? s( up move_pick1 down pick ) ) f( have_block? s( up move_pick2 down pick ) ) ) ) "
           "up move_place down place ) )")


def random_trees(scenario: int, n: int, seed: int) -> list[tuple[str, ...]]:
    """``n`` random valid trees over the scenario's minimal skill set, 10-40 nodes."""
    names = OfficeWorld(scenario).catalogue.names
    conds = [x for x in names if x.endswith("?")]
    acts = [x for x in names if not x.endswith("?")]
    rnd = random.Random(seed)
    out: list[tuple[str, ...]] = []

    def build(parent: str | None, depth: int, toks: list[str]) -> None:
        opener = rnd.choice([t for t in (SEQUENCE, FALLBACK) if t != parent])
        toks.append(opener)
        k = rnd.randint(1, 5)
        prev = None
        for j in range(k):
            x = rnd.random()
            if depth < 4 and x < 0.3:
                build(opener, depth + 1, toks)
                prev = None
            elif j < k - 1 and x < 0.55:
                c = rnd.choice([c for c in conds if c != prev])
                toks.append(c)
                prev = c
            else:
                toks.append(rnd.choice(acts))
                prev = None
        toks.append(CLOSE)

    while len(out) < n:
        toks: list[str] = []
        build(None, 1, toks)
        size = sum(t != CLOSE for t in toks)
        if 10 <= size <= 40 and is_valid_tokens(toks, names):
            out.append(tuple(toks))
    return out


def timeit(fn, items, seconds: float, rounds: int = 5) -> dict:
    """Call ``fn(item)`` cyclically over ``items``; best and median microseconds per call over rounds.

    Both wall-clock and process CPU time are measured: on a shared, loaded
    machine the CPU time is the fairer figure (it excludes time the process
    spent waiting for a core).
    """
    fn(items[0])  # warm up
    per_round = seconds / rounds
    wall, cpu = [], []
    calls_total = 0
    batch = items if len(items) > 1 else items * 50
    for _ in range(rounds):
        calls = 0
        c0 = time.process_time()
        t0 = time.perf_counter()
        t1 = t0
        while t1 - t0 < per_round:
            for it in batch:
                fn(it)
            calls += len(batch)
            t1 = time.perf_counter()
        c1 = time.process_time()
        wall.append((t1 - t0) / calls * 1e6)
        cpu.append((c1 - c0) / calls * 1e6)
        calls_total += calls
    best = min(wall)
    return {"us_per_eval": best, "evals_per_s": 1e6 / best, "median_us": statistics.median(wall),
            "cpu_us_per_eval": min(cpu), "calls": calls_total}


def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return {"cpu": cpu, "cores": os.cpu_count(), "python": sys.version.split()[0],
            "implementation": platform.python_implementation(), "platform": platform.platform(),
            "numpy": np.__version__, "loadavg_at_start": load}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=1.0, help="time budget per measurement (default 1.0)")
    ap.add_argument("--profile", default="deterministic", help="failure profile (default deterministic)")
    ap.add_argument("--json", action="store_true", help="print one JSON document instead of the table")
    ap.add_argument("--no-python", action="store_true", help="skip the (slow) Python reference")
    args = ap.parse_args()

    workloads = [
        ("scenario-1 example", 1, [tuple(tokenize_compact(S1_TREE))]),
        ("scenario-2 example", 2, [tuple(tokenize_compact(S2_TREE))]),
        ("random mix s1", 1, random_trees(1, 200, 1)),
        ("random mix s2", 2, random_trees(2, 200, 2)),
    ]
    engines = ["c"] if _fast is not None else []
    if not args.no_python:
        engines.append("python")
    rows = []
    for label, scenario, trees in workloads:
        for engine in engines:
            world = OfficeWorld(scenario, args.profile, engine=engine)
            ev = Evaluator(world)
            rng = np.random.default_rng(0)
            # the Python engine is ~100x slower: give it the same time, fewer calls
            secs = args.seconds
            paths = [
                ("evaluator", lambda t, ev=ev, rng=rng: ev(t, rng)),
                ("run_seeded", lambda t, w=world: w.run_seeded(t, 12345)),
            ]
            if engine == "c":
                coded = {t: encode(t) for t in trees}
                probs = world.profile.as_tuple()
                paths.append(("raw", lambda t, sc=scenario, p=probs, c=coded: _fast.run(c[t], sc, p, 12345)))
            for path, fn in paths:
                r = timeit(fn, trees, secs)
                rows.append({"workload": label, "scenario": scenario, "engine": engine, "path": path,
                             "trees": len(trees), **r})
    # sanity check printed with the figures: the example trees complete
    s1 = OfficeWorld(1, args.profile).run_seeded(tokenize_compact(S1_TREE), 1)
    s2 = OfficeWorld(2, args.profile).run_seeded(tokenize_compact(S2_TREE), 1)
    checks = {"s1_completed": s1.completed, "s1_ticks": [r.ticks for r in s1.runs],
              "s2_completed": s2.completed, "s2_ticks": [r.ticks for r in s2.runs]}
    doc = {"machine": machine(), "profile": args.profile, "seconds": args.seconds, "results": rows, "checks": checks}
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    m = doc["machine"]
    print(f"cpu     {m['cpu']} ({m['cores']} cores), load average at start {m['loadavg_at_start']}")
    print(f"python  {m['implementation']} {m['python']} on {m['platform']}, numpy {m['numpy']}")
    print(f"profile {args.profile}; {args.seconds:g} s per measurement, best of 5 rounds (median in brackets)")
    print(f"checks  {checks}")
    print()
    print(f"{'workload':20s} {'engine':7s} {'path':11s} {'us/eval':>10s} {'(median)':>10s} {'evals/s':>11s} {'cpu us/eval':>12s}")
    for r in rows:
        print(f"{r['workload']:20s} {r['engine']:7s} {r['path']:11s} {r['us_per_eval']:10.2f} "
              f"{'(' + format(r['median_us'], '.2f') + ')':>10s} {r['evals_per_s']:11.0f} {r['cpu_us_per_eval']:12.2f}")
    # speed-up of the compiled engine on the full path
    by = {(r["workload"], r["engine"], r["path"]): r["us_per_eval"] for r in rows}
    if "python" in engines and "c" in engines:
        print()
        for label, _, _ in workloads:
            for path in ("evaluator", "run_seeded"):
                print(f"speed-up c vs python, {label:20s} {path:11s} {by[(label, 'python', path)] / by[(label, 'c', path)]:7.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
