"""Statistics over runs: mean learning curves, episodes to a threshold, tests between arms."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["Curve", "mean_curve", "episodes_to_reach", "summarise_arm", "mann_whitney", "ArmSummary"]


@dataclass(frozen=True)
class Curve:
    """Best fitness against cumulative episodes of one run (one point per generation)."""

    episodes: tuple[int, ...]
    best: tuple[float, ...]

    def best_at(self, grid: np.ndarray) -> np.ndarray:
        """Best-so-far fitness at each episode count of ``grid`` (NaN before the first point)."""
        ep = np.asarray(self.episodes, dtype=float)
        best = np.maximum.accumulate(np.asarray(self.best, dtype=float))
        idx = np.searchsorted(ep, grid, side="right") - 1
        out = np.where(idx >= 0, best[np.clip(idx, 0, None)], np.nan)
        return out


def mean_curve(curves: Sequence[Curve], points: int = 400,
               log: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(grid, mean, low, high): the mean best fitness over runs and a band (min..max of the middle 50 %).

    ``log``: grid points evenly spaced on a log scale of episodes (for a log axis).
    """
    top = max(c.episodes[-1] for c in curves)
    start = min(c.episodes[0] for c in curves)
    if log:
        grid = np.unique(np.geomspace(max(start, 1), max(top, start, 1), points))
    else:
        grid = np.linspace(start, top, points)
    values = np.vstack([c.best_at(grid) for c in curves])
    with np.errstate(all="ignore"):
        mean = np.nanmean(values, axis=0)
        low = np.nanpercentile(values, 25, axis=0)
        high = np.nanpercentile(values, 75, axis=0)
    return grid, mean, low, high


def episodes_to_reach(curve: Curve, threshold: float) -> int | None:
    """Episodes spent when the best fitness first reached ``threshold`` (None: never)."""
    for e, b in zip(curve.episodes, curve.best):
        if b >= threshold:
            return int(e)
    return None


@dataclass(frozen=True)
class ArmSummary:
    runs: int
    final_mean: float
    final_sd: float
    success_rate: float
    reach_median: float | None
    reach_q1: float | None
    reach_q3: float | None
    never_reached: int
    episodes_mean: float


def summarise_arm(finals: Sequence[float], successes: Sequence[bool], reach: Sequence[int | None],
                  episodes: Sequence[int]) -> ArmSummary:
    f = np.asarray(finals, dtype=float)
    reached = np.asarray([r for r in reach if r is not None], dtype=float)
    q = np.percentile(reached, [25, 50, 75]) if reached.size else [None, None, None]
    return ArmSummary(
        runs=len(f),
        final_mean=float(f.mean()),
        final_sd=float(f.std(ddof=1)) if len(f) > 1 else 0.0,
        success_rate=float(np.mean(successes)) if len(successes) else 0.0,
        reach_median=None if q[1] is None else float(q[1]),
        reach_q1=None if q[0] is None else float(q[0]),
        reach_q3=None if q[2] is None else float(q[2]),
        never_reached=sum(r is None for r in reach),
        episodes_mean=float(np.mean(episodes)),
    )


def mann_whitney(a: Sequence[float], b: Sequence[float]) -> tuple[float, float]:
    """Two-sided Mann-Whitney U test: (U of ``a``, p-value); (nan, nan) with too few runs."""
    if len(a) < 2 or len(b) < 2:
        return math.nan, math.nan
    from scipy.stats import mannwhitneyu

    values = np.concatenate([np.asarray(a, float), np.asarray(b, float)])
    if np.all(values == values[0]):  # (not ptp: a run that never reached a threshold is +inf)
        return float(len(a) * len(b) / 2), 1.0  # all equal: no evidence of a difference
    res = mannwhitneyu(a, b, alternative="two-sided")
    return float(res.statistic), float(res.pvalue)
