"""A cheap, deterministic stand-in for a world: fitness from the tree and the episode seed."""

NODES = (("a", "b", "c", "d"), ("x?", "y?"))


def toy_fitness(tokens, seed):
    n = sum(1 for t in tokens if t != ")")
    score = -abs(n - 9) - 0.3 * tokens.count("a") + 0.2 * tokens.count("x?") + 0.1 * tokens.count("f(")
    return score + (seed % 1000) * 1e-6


class Counting:
    """Counts its calls (serial use only)."""

    def __init__(self):
        self.calls = []

    def __call__(self, tokens, seed):
        self.calls.append((tuple(tokens), seed))
        return toy_fitness(tokens, seed)


class Dies:
    """Raises after ``after`` calls: a crash in the middle of a generation."""

    def __init__(self, after):
        self.after = after
        self.n = 0

    def __call__(self, tokens, seed):
        self.n += 1
        if self.n > self.after:
            raise KeyboardInterrupt("killed")
        return toy_fitness(tokens, seed)
