"""Runs many GP runs, in parallel, resumably: a finished run is never redone."""

from __future__ import annotations

import json
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable, Iterable, Sequence

from .._errors import ConfigError, LlmgpbtError
from .._io import write_json
from ._suite import RunSpec

__all__ = ["run_all", "load_result", "RESULT_FILE"]

RESULT_FILE = "result.json"


def load_result(run_dir: Path) -> dict | None:
    """The finished run's result, or None if the run has not finished."""
    path = run_dir / RESULT_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if data.get("finished") else None


def _execute(spec_dict: dict, run_dir: str) -> dict:
    # in a worker process: import here so the pool start-up stays cheap
    from ._run import execute_run

    spec = RunSpec(**spec_dict)
    path = Path(run_dir)
    path.mkdir(parents=True, exist_ok=True)
    write_json(path / "spec.json", spec.to_dict())
    result = execute_run(spec, path)
    result["finished"] = True
    result["spec"] = spec.to_dict()
    write_json(path / RESULT_FILE, result)  # the search dropped its own bulky resume state when it finished
    return result


def run_all(specs: Sequence[RunSpec], runs_dir: Path, *, workers: int = 1, ray_address: str | None = None,
            log: Callable[[str], None] = lambda m: print(m, file=sys.stderr)) -> dict[str, dict]:
    """Execute every spec not finished yet; returns key -> result for all specs."""
    runs_dir.mkdir(parents=True, exist_ok=True)
    results: dict[str, dict] = {}
    todo: list[RunSpec] = []
    seen: set[str] = set()
    for spec in specs:
        key = spec.key()
        if key in seen:
            continue
        seen.add(key)
        done = load_result(runs_dir / key)
        if done is not None:
            results[key] = done
        else:
            todo.append(spec)
    log(f"{len(results)} run(s) already finished, {len(todo)} to do")
    if not todo:
        return results
    start = time.monotonic()

    def report(i: int, key: str, res: dict) -> None:
        results[key] = res
        log(f"[{i}/{len(todo)}] {key}: best {res['final_best']:.3f}, {res['episodes']} episodes, "
            f"{res['seconds']:.1f} s (elapsed {time.monotonic() - start:.0f} s)")

    if ray_address:
        _run_ray(todo, runs_dir, ray_address, report)
    elif workers <= 1:
        for i, spec in enumerate(todo, 1):
            report(i, spec.key(), _execute(spec.to_dict(), str(runs_dir / spec.key())))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = {pool.submit(_execute, s.to_dict(), str(runs_dir / s.key())): s for s in todo}
            for i, fut in enumerate(as_completed(futs), 1):
                spec = futs[fut]
                try:
                    report(i, spec.key(), fut.result())
                except LlmgpbtError:
                    raise
                except Exception as exc:  # a worker crash: say which run, keep the others' results
                    log("".join(traceback.format_exception(exc)))
                    raise ConfigError(f"run {spec.key()} failed: {exc}") from None
    return results


def _run_ray(todo: Iterable[RunSpec], runs_dir: Path, address: str, report) -> None:
    try:
        import ray
    except ImportError:
        raise ConfigError("--ray needs Ray: pip install 'llmgpbt[ray]'") from None
    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(_execute)
    refs = {remote.remote(s.to_dict(), str(runs_dir / s.key())): s for s in todo}
    i = 0
    pending = list(refs)
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        for ref in ready:
            i += 1
            report(i, refs[ref].key(), ray.get(ref))
