"""What is known about good trees in the office world: best fitness per scenario, reference trees.

Provenance (docs/office-world.md, "How good is a result?"): the better of
the best fitness any of our recorded runs reached (docs/results/*/exp*/curves.csv)
and the best of 2000 seeded episodes (``Evaluator.score(tokens, seed)``,
seeds 0-1999) of the reference trees below.  The published benchmark gives one tree and two
reference points for scenario 1.
"""

from __future__ import annotations

from .._protocol import Reference

__all__ = ["office_reference", "REFERENCE_TREES"]

_S1_OPTIMUM = "f( task_done? s( localise up f( have_block? s( tuck move_pick0 ) ) down pick move_place place ) )"


def _fetch_and_place(k: int) -> str:
    return f"f( cube{k}_placed? s( up f( have_block? s( tuck move_pick{k} ) ) down pick move_place place ) )"


#: scenario -> named reference trees (compact text); each completes its scenario in the deterministic profile
REFERENCE_TREES: dict[int, tuple[tuple[str, str], ...]] = {
    1: (
        ("optimum", _S1_OPTIMUM),  # the benchmark's published tree, about -15.0
        ("no-guard", _S1_OPTIMUM[len("f( task_done? "):-2]),  # completes, but keeps ticking: about -98
        ("never-moves", "s( localise up down tuck pick place )"),  # does not complete: below -700
    ),
    2: (
        # the best tree of `llmgpbt evolve --method paper --scenario 2 --seed 1 --target -21` (about -21.6)
        ("best-gp", "f( task_done? s( localise down f( s( up have_block? move_place place ) s( table0_visited? "
                    "move_pick2 ) s( tuck table1_visited? move_pick0 ) move_pick1 ) pick ) )"),
    ),
    3: (
        ("three-fetches", "f( task_done? s( localise " + " ".join(_fetch_and_place(k) for k in range(3)) + " ) )"),
    ),
}

#: scenario -> (best known fitness, where it comes from)
_BEST: dict[int, tuple[float, str]] = {
    1: (-14.973339678792275, "best of 2000 seeded episodes of the reference tree 'optimum' (our recorded runs: "
                             "-14.9767, docs/results/detailed/exp1)"),
    2: (-20.521054756353, "best of our recorded runs (docs/results/detailed/exp1, LLM-GP-BT, seed 1)"),
    3: (-48.816179551467975, "best of 2000 seeded episodes of the reference tree 'three-fetches' (no recorded runs)"),
}


def office_reference(scenario: int, deterministic: bool = True) -> Reference:
    """The office world's reference for ``scenario`` (the figure is that of the deterministic profile)."""
    best, source = _BEST[scenario]
    if not deterministic:
        source += "; deterministic profile: failures only lower the mean of a stochastic profile"
    return Reference(best, REFERENCE_TREES[scenario], source)
