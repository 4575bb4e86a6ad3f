"""Pure-Python reference model of the office world (its rules: docs/specs.md, "Office world").

It is the readable statement of the benchmark's behaviour; the C evaluator
(``_office_fast``) is checked against it draw for draw.  Every random draw
goes through ``self.rand()`` in the order written here; that order is part
of the contract with the C code.
"""

from __future__ import annotations

import math
from typing import Callable

from ...bt import ActionHooks, TickEngine, run_ticks
from ._geometry import (
    ARM_SKILLS,
    CUBE_GOAL,
    INITIAL_ESTIMATE,
    MOVES,
    PICK_POSES,
    PICK_REACH,
    PLACE_POSE,
    SAFE_EXTRA_PATH,
    SPAWN,
    SPEED,
    FailureProfile,
)

__all__ = ["OfficeState", "run_reference"]


def _d2(a, b) -> float:
    dx = a[0] - b[0]
    dy = a[1] - b[1]
    return math.sqrt(dx * dx + dy * dy)


def _d3(a, b) -> float:
    dx = a[0] - b[0]
    dy = a[1] - b[1]
    dz = a[2] - b[2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def _heading(pose) -> tuple[float, float]:
    if pose == SPAWN:
        return (0.0, 1.0)
    if pose == PICK_POSES[0] or pose == PICK_POSES[1]:
        return (0.0, -1.0)
    if pose == PICK_POSES[2]:
        return (-1.0, 0.0)
    return (1.0, 0.0)


class OfficeState:
    """One episode's world: robot, cubes, feedback values and the two flags."""

    def __init__(self, cube_spawns, profile: FailureProfile, rand: Callable[[], float]) -> None:
        self.p = profile
        self.stochastic = not profile.deterministic
        self.rand = rand
        self.localised = False
        self.head = "Down"
        self.arm = "Stretched"
        self.pose = SPAWN
        self.holding = -1
        self.visited = [False, False, False]
        n = len(cube_spawns)
        # spawn records are mutable points; a cube whose position is shared
        # with its record moves the record too (the benchmark's aliasing quirk)
        self.record = [list(c) for c in cube_spawns]
        self.own = [list(c) for c in cube_spawns]
        self.shared = [True] * n
        self.estimate = INITIAL_ESTIMATE
        self.elapsed = 0.0
        self.failure_pb = 0.0
        self.manipulating = False
        self.moving = False
        self._recompute()

    # -- cube positions -------------------------------------------------
    def cube(self, i: int) -> list[float]:
        return self.record[i] if self.shared[i] else self.own[i]

    def _drop_to_record(self, i: int) -> None:
        self.shared[i] = True

    def _drop_to_copy(self, i: int) -> None:
        self.own[i] = list(self.record[i])
        self.shared[i] = False

    # -- feedback -------------------------------------------------------
    def _recompute(self) -> None:
        self.loc_error = _d2(self.estimate, self.pose)
        self.cube_goal_dist = [_d3(self.cube(i), CUBE_GOAL) for i in range(len(self.record))]
        self.robot_cube_dist = [_d2(self.pose, self.cube(i)) for i in range(len(self.record))]

    def feedback(self) -> None:
        r = self.rand
        if self.localised:
            self.estimate = (self.pose[0] + 0.1 * r(), self.pose[1] + 0.1 * r())
        else:
            self.estimate = (self.estimate[0] + 1.5 + r(), self.estimate[1] + 1.5 + r())
        if self.holding >= 0:
            c = self.cube(self.holding)
            hx, hy = _heading(self.pose)
            c[0] = self.pose[0] + 0.3 * hx + (-0.1 + 0.2 * r())
            c[1] = self.pose[1] + 0.3 * hy + (-0.1 + 0.2 * r())
            c[2] = 1.3 + 0.1 * r()
        self._recompute()

    def _fails(self, p: float) -> bool:
        return self.stochastic and self.rand() < p

    # -- skills ---------------------------------------------------------
    def localise(self) -> bool:
        if self._fails(self.p.p_loc):
            self.localised = False
            self.failure_pb += self.p.p_loc
        else:
            self.localised = True
        self.feedback()
        self.elapsed += 7
        return self.localised

    def set_head(self, head: str) -> bool:
        self.head = head
        self.elapsed += 2
        return True

    def set_arm(self, conf: str) -> bool:
        self.arm = conf
        self.elapsed += 3
        if self.holding >= 0:
            self._drop_to_record(self.holding)
            self.holding = -1
        self.feedback()
        return True

    def move(self, target, safe: bool) -> bool:
        past = self.estimate
        ok = False
        if self.pose == target:
            ok = True
        elif self.localised and self.head == "Up" and self.arm in ("Tucked", "Pick"):
            r = self.rand() if self.stochastic and not safe else 1.0
            d = self.p.p_drop if (self.holding >= 0 and not safe) else 0.0
            l = 0.0 if safe else self.p.p_lost
            half = ((target[0] + past[0]) / 2, (target[1] + past[1]) / 2)
            if r < d * l:
                self._arrive(half)
                self.localised = False
                self._lose_cube()
                self.failure_pb += d * l
            elif r - d * l < (1 - l) * d:
                self.pose = half
                self._lose_cube()
                self.failure_pb += (1 - l) * d
            elif r - d < l * (1 - d):
                self._arrive(half)
                self.localised = False
                self.failure_pb += l * (1 - d)
            else:
                self._arrive(target)
                ok = True
        self.elapsed += (_d2(self.pose, past) + SAFE_EXTRA_PATH * safe) / SPEED
        self.feedback()
        return ok

    def _arrive(self, where) -> None:
        """Stop at ``where`` and re-estimate the pose there (two draws, x first)."""
        self.pose = where
        self.estimate = (where[0] + 0.1 * self.rand(), where[1] + 0.1 * self.rand())

    def _lose_cube(self) -> None:
        if self.holding >= 0:
            self._drop_to_copy(self.holding)
            self.holding = -1

    def _at_pick_pose(self) -> bool:
        return self.pose in PICK_POSES

    def pick(self) -> bool:
        ok = False
        ready = self.localised and self.head == "Down" and self.arm == "Tucked" and (self._at_pick_pose() or self.pose == PLACE_POSE)
        if ready and self.robot_cube_dist and min(self.robot_cube_dist) < PICK_REACH:
            if self._fails(self.p.p_pick):
                self.failure_pb += self.p.p_pick
            else:
                dists = self.robot_cube_dist
                self.holding = dists.index(min(dists))
                self.arm = "Pick"
                ok = True
        self.feedback()
        self.elapsed += 12
        return ok

    def place(self) -> bool:
        ok = False
        at_pick = self._at_pick_pose()
        ready = self.localised and self.head == "Down" and (
            (self.arm == "Tucked" and at_pick) or (self.arm == "Pick" and self.pose == PLACE_POSE)
        )
        if ready and self.holding >= 0:
            if self._fails(self.p.p_place):
                self.failure_pb += self.p.p_place
            else:
                i = self.holding
                self.arm = "Place"
                self.holding = -1
                if self.pose == PLACE_POSE:
                    self.own[i] = list(CUBE_GOAL)
                    self.shared[i] = False
                else:
                    self._drop_to_copy(i)
                ok = True
        self.feedback()
        self.elapsed += 5
        return ok

    def mark_visited(self) -> None:
        for k, p in enumerate(PICK_POSES):
            if self.pose == p:
                self.visited[k] = True

    # -- conditions -----------------------------------------------------
    def cube_placed(self, i: int) -> bool:
        return i < len(self.record) and tuple(self.cube(i)) == CUBE_GOAL and self.holding < 0

    def task_done(self) -> bool:
        return sum(self.cube_goal_dist) == 0

    # -- binding leaf names (the engine's Leaves protocol) --------------
    def condition(self, name: str) -> Callable[[], bool]:
        if name == "have_block?":
            return lambda: self.holding >= 0
        if name == "task_done?":
            return self.task_done
        if name == "localised?":
            return lambda: self.localised
        if name == "tucked?":
            return lambda: self.arm == "Tucked"
        if name in ("cube0_placed?", "cube1_placed?", "cube2_placed?"):
            i = int(name[4])
            return lambda: self.cube_placed(i)
        if name in ("table0_visited?", "table1_visited?", "table2_visited?"):
            k = int(name[5])
            return lambda: self.visited[k]
        raise KeyError(name)

    def _manip(self, execute: Callable[[], bool], reset: Callable[[], bool], after=lambda: None) -> ActionHooks:
        def start() -> None:
            self.manipulating = True

        def run() -> bool:
            self.manipulating = False
            return execute()

        return ActionHooks(reset=reset, execute=run, start=start, after=after)

    def action(self, name: str) -> ActionHooks:
        if name == "localise":
            return ActionHooks(reset=lambda: not self.localised, execute=self.localise)
        if name == "up":
            return ActionHooks(reset=lambda: self.head != "Up" and not self.manipulating, execute=lambda: self.set_head("Up"))
        if name == "down":
            return ActionHooks(reset=lambda: self.head != "Down" and not self.moving, execute=lambda: self.set_head("Down"))
        if name in ARM_SKILLS:
            conf = ARM_SKILLS[name]
            return self._manip(lambda: self.set_arm(conf), lambda: self.arm != conf)
        if name == "pick":
            return self._manip(self.pick, lambda: self.holding < 0, after=self.mark_visited)
        if name == "place":
            return self._manip(self.place, lambda: self.holding >= 0)
        if name in MOVES:
            target, safe = MOVES[name]

            def start() -> None:
                self.moving = True

            def run() -> bool:
                self.moving = False
                return self.move(target, safe)

            return ActionHooks(reset=lambda: self.pose != target, execute=run, start=start)
        raise KeyError(name)

    def terms(self) -> dict[str, float]:
        placed = sum(1 for d in self.cube_goal_dist if d == 0)
        return {
            "cube_goal_dist": sum(self.cube_goal_dist),
            "loc_error": self.loc_error,
            "robot_cube_dist": sum(self.robot_cube_dist),
            "elapsed": self.elapsed,
            "failure_pb": self.failure_pb,
            "cubes_placed": float(placed),
            "holding": float(self.holding >= 0),
        }


def run_reference(tokens, cube_sets, profile: FailureProfile, seed: int) -> list[tuple[dict[str, float], int]]:
    """Run ``tokens`` once per cube set (scenario 2: three) from one stream.

    Returns per run the terms and the number of ticks.
    """
    from ._stream import SplitMix64

    stream = SplitMix64(seed)
    out = []
    for cubes in cube_sets:
        state = OfficeState(cubes, profile, stream.random)
        engine = TickEngine(tokens, state)
        ticks = run_ticks(engine)
        out.append((state.terms(), ticks))
    return out
