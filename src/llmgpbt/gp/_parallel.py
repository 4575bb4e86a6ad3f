"""Maps for evaluating many trees: serial, a process pool, Ray (optional extra).

Every map returns results in the order of its inputs, and the engine gives
each evaluation its own seed (see :func:`llmgpbt.gp.tree_seed`), so serial
and parallel runs of the same seed are bit-identical.
"""

from __future__ import annotations

import math
import os
import pickle
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Sequence

from .._errors import ConfigError

__all__ = ["serial_map", "ProcessPoolMap", "RayMap", "make_map"]


def serial_map(fn: Callable[[Any], float], items: Sequence[Any]) -> list[float]:
    return [fn(x) for x in items]


_WORKER_FN: Callable[[Any], float] | None = None


def _install(payload: bytes) -> None:
    global _WORKER_FN
    _WORKER_FN = pickle.loads(payload)


def _run_chunk(items: Sequence[Any]) -> list[float]:
    fn = _WORKER_FN
    assert fn is not None, "worker not initialised"
    return [fn(x) for x in items]


def _chunks(items: Sequence[Any], parts: int) -> list[Sequence[Any]]:
    size = max(1, math.ceil(len(items) / parts))
    return [items[i:i + size] for i in range(0, len(items), size)]


class ProcessPoolMap:
    """``pool(fn, items)``: evaluate in ``workers`` processes (results in input order).

    The function is sent to each worker once (when the pool starts, or when
    a different function is passed); only the items travel per call.  Use as
    a context manager or call :meth:`close`.
    """

    def __init__(self, workers: int | None = None, chunks_per_worker: int = 2) -> None:
        workers = (os.cpu_count() or 1) if workers is None else workers
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ConfigError(f"workers must be a whole number >= 1, not {workers!r}")
        self.workers = workers
        self.chunks_per_worker = max(1, int(chunks_per_worker))
        self._pool: ProcessPoolExecutor | None = None
        self._fn: Any = None

    def _start(self, fn: Callable[[Any], float]) -> ProcessPoolExecutor:
        if self._pool is None or fn is not self._fn:
            self.close()
            try:
                payload = pickle.dumps(fn)
            except Exception as exc:  # noqa: BLE001 - any pickling failure
                raise ConfigError(f"the evaluation function cannot be sent to worker processes: {exc}") from None
            self._pool = ProcessPoolExecutor(self.workers, initializer=_install, initargs=(payload,))
            self._fn = fn
        return self._pool

    def __call__(self, fn: Callable[[Any], float], items: Sequence[Any]) -> list[float]:
        items = list(items)
        if not items:
            return []
        pool = self._start(fn)
        out: list[float] = []
        for part in pool.map(_run_chunk, _chunks(items, self.workers * self.chunks_per_worker)):
            out.extend(part)
        return out

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
            self._fn = None

    def __enter__(self) -> "ProcessPoolMap":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __getstate__(self):  # a pool does not travel
        raise TypeError("ProcessPoolMap cannot be pickled")


def _import_ray():
    try:
        import ray  # type: ignore[import-not-found]
    except ImportError:
        raise ConfigError("the Ray backend needs Ray: pip install 'llmgpbt[ray]'") from None
    return ray


class RayMap:
    """``ray_map(fn, items)`` on a Ray cluster (``address=None``: a local instance).

    The function is put in the object store once; items go in chunks of
    ``chunk`` evaluations; results come back in input order.
    """

    def __init__(self, address: str | None = None, workers: int | None = None, chunk: int = 16,
                 **init_options: Any) -> None:
        ray = _import_ray()
        self._ray = ray
        if not ray.is_initialized():
            opts = dict(init_options)
            if address is not None:
                opts["address"] = address
            elif workers is not None:
                opts["num_cpus"] = workers
            ray.init(ignore_reinit_error=True, include_dashboard=False, log_to_driver=False, **opts)
            self._owns = True
        else:
            self._owns = False
        self.chunk = max(1, int(chunk))
        self._remote = ray.remote(_ray_chunk)
        self._fn: Any = None
        self._ref: Any = None

    def __call__(self, fn: Callable[[Any], float], items: Sequence[Any]) -> list[float]:
        items = list(items)
        if not items:
            return []
        if fn is not self._fn:
            self._ref = self._ray.put(fn)
            self._fn = fn
        futures = [self._remote.remote(self._ref, items[i:i + self.chunk]) for i in range(0, len(items), self.chunk)]
        out: list[float] = []
        for part in self._ray.get(futures):
            out.extend(part)
        return out

    def close(self) -> None:
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()
        self._owns = False

    def __enter__(self) -> "RayMap":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _ray_chunk(fn: Callable[[Any], float], items: Sequence[Any]) -> list[float]:
    return [fn(x) for x in items]


def make_map(workers: int = 1, backend: str = "process") -> Any:
    """``serial_map`` for one worker, else a :class:`ProcessPoolMap` or :class:`RayMap` (close it after)."""
    if backend not in ("process", "ray"):
        raise ConfigError(f"unknown parallel backend {backend!r}; known: process, ray")
    if backend == "ray":
        return RayMap(workers=workers)
    if workers == 1:
        return serial_map
    return ProcessPoolMap(workers)
