"""The office world's random stream: SplitMix64.

The C evaluator and the Python reference draw from the same generator so
that the two can be checked against each other draw for draw.  An episode's
stream is seeded from the caller's ``numpy.random.Generator``.
"""

from __future__ import annotations

_MASK = (1 << 64) - 1
_SCALE = 1.0 / (1 << 53)


class SplitMix64:
    """Uniform doubles in [0, 1) from a 64-bit seed."""

    __slots__ = ("state",)

    def __init__(self, seed: int) -> None:
        self.state = seed & _MASK

    def random(self) -> float:
        self.state = (self.state + 0x9E3779B97F4A7C15) & _MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        z ^= z >> 31
        return (z >> 11) * _SCALE


def episode_seed(rng) -> int:
    """Draw one 63-bit episode seed from a ``numpy.random.Generator``.

    Reads the bit generator directly (``random_raw``): a tenth of the cost of
    ``rng.integers`` on this hot path, and as reproducible.
    """
    return int(rng.bit_generator.random_raw()) >> 1
