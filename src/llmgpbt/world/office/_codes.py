"""Integer codes of the office nodes, shared by the Python side and the C evaluator.

``CODE_*``, ``LEAF_BASE`` and ``LEAF_NAMES`` are the C engine's tables too:
setup.py reads them from this source (without importing the package) and
writes ``_tables.h``, so keep them literals.  The C engine tests ranges of
leaves: conditions come first, the moves and the arm skills are consecutive
(the generator checks this).
"""

from __future__ import annotations

from array import array

from ...bt import CLOSE, FALLBACK, SEQUENCE, parallel_threshold

CODE_CLOSE, CODE_SEQ, CODE_FB, CODE_PAR = 0, 1, 2, 3
LEAF_BASE = 10

#: leaf names in code order (the C enum L_<NAME> is generated in this order)
LEAF_NAMES = (
    # conditions
    "have_block?", "cube0_placed?", "cube1_placed?", "cube2_placed?", "task_done?",
    "localised?", "tucked?", "table0_visited?", "table1_visited?", "table2_visited?",
    # actions
    "localise", "up", "down", "tuck", "stretch", "all_up", "all_down",
    "move_pick0", "move_pick1", "move_pick2", "move_place", "move_pick_s", "move_place_s",
    "move_rand_1", "move_rand_2", "move_rand_3", "move_rand_4", "move_rand_5",
    "move_rand_6", "move_rand_7", "move_rand_8", "move_rand_9", "move_spawn", "move_origin",
    "pick", "place",
)
CODES = {SEQUENCE: CODE_SEQ, FALLBACK: CODE_FB, CLOSE: CODE_CLOSE}
CODES.update({name: LEAF_BASE + i for i, name in enumerate(LEAF_NAMES)})


try:  # the compiled table lookup; it raises KeyError on a Parallel or an unknown token
    from ._fast import encode as _fast_encode  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - only on a broken build
    _fast_encode = None


def encode(tokens) -> bytes:
    """Tokens -> int16 codes (a Parallel is its code followed by its threshold)."""
    if _fast_encode is not None:
        try:
            return _fast_encode(tokens, CODES)
        except KeyError:
            pass  # a Parallel (or an unknown name): the general path below
    out = array("h")
    codes = CODES
    for t in tokens:
        c = codes.get(t)
        if c is None:
            z = parallel_threshold(t)
            if z is None:
                raise KeyError(t)
            out.append(CODE_PAR)
            out.append(z)
        else:
            out.append(c)
    return out.tobytes()
