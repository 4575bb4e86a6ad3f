"""Noise-aware comparison of trees whose fitness is a mean over episodes (racing).

A tree's fitness is the mean of its episodes; its uncertainty the standard
error of that mean.  Two trees are told apart only when their means differ
by more than ``z`` standard errors; otherwise the one with fewer episodes
gets more (:func:`compare`).  The tree returned at the end comes out of a
final race among the best contenders (successive halving: every contender
gets episodes, the worse half is dropped, the rest get more).
"""

from __future__ import annotations

import math
from typing import Sequence

__all__ = ["mean", "std", "stderr", "compare", "interval", "halving_schedule"]


def mean(values: Sequence[float]) -> float:
    """The mean of a tree's episodes (``-inf`` when any episode is ``-inf``)."""
    if not values:
        return -math.inf
    if any(v == -math.inf for v in values):
        return -math.inf
    return math.fsum(values) / len(values)


def std(values: Sequence[float]) -> float:
    """Sample standard deviation (0 for fewer than two finite episodes)."""
    n = len(values)
    if n < 2 or any(math.isinf(v) for v in values):
        return 0.0
    m = math.fsum(values) / n
    return math.sqrt(math.fsum((v - m) ** 2 for v in values) / (n - 1))


def stderr(values: Sequence[float], spread: float = 0.0) -> float:
    """Standard error of the mean; ``spread`` stands in for the spread a single episode cannot show."""
    n = len(values)
    if not n:
        return math.inf
    return (std(values) if n >= 2 else spread) / math.sqrt(n)


def compare(challenger: Sequence[float], incumbent: Sequence[float], z: float, spread: float = 0.0) -> int:
    """+1 the challenger's mean is better by more than ``z`` standard errors, -1 worse, 0 not sure yet.

    ``spread`` is the episode spread assumed for a tree with a single episode.
    """
    mc, mi = mean(challenger), mean(incumbent)
    if mc == -math.inf or mi == -math.inf:
        return (mc > mi) - (mc < mi)
    se = math.hypot(stderr(challenger, spread), stderr(incumbent, spread))
    d = mc - mi
    if d > z * se:
        return 1
    if d < -z * se:
        return -1
    return 0


def interval(values: Sequence[float], z: float = 1.96) -> tuple[float, float]:
    """The normal-approximation confidence interval of a tree's mean."""
    m = mean(values)
    h = z * stderr(values)
    return (m - h, m + h)


def halving_schedule(contenders: int, episodes: int) -> list[tuple[int, int]]:
    """Rounds of the final race: (contenders kept, episodes each) for successive halving.

    The last round leaves the winner with ``episodes`` episodes; every
    earlier round halves the field and the episodes.
    """
    rounds: list[tuple[int, int]] = []
    k, n = 1, episodes
    while True:
        rounds.append((k, max(1, n)))
        if k >= contenders:
            break
        k = min(contenders, 2 * k)
        n //= 2
    rounds.reverse()
    return rounds
