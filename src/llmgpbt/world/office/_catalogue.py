"""The office robot's skills, their descriptions and the skill sets of the benchmark."""

from __future__ import annotations

from ...bt import Skill, SkillCatalogue
from ..._errors import ConfigError, UnknownNameError

_DRIVE = "It can only drive when it is localised, its head is up and its arm is tucked (or it is holding the cube)."
_PICK = "It can only pick when it is localised, its head is down, its arm is tucked and it stands at a table with the cube in reach."
_PLACE = "It can only place when it is localised, its head is down and it stands at a table while holding the cube."
_DROP = "Moving the arm while holding the cube makes it drop the cube."


def _move(name: str, where: str, extra: tuple[str, ...] = ()) -> Skill:
    return Skill(name, "action", f"drive to {where}.", (_DRIVE,) + extra)


def _arm(name: str, what: str) -> Skill:
    return Skill(name, "action", f"{what}.", (_DROP,))


ALL_SKILLS: dict[str, Skill] = {
    s.name: s
    for s in (
        Skill("localise", "action", "run the localisation filter so the robot knows where it is.",
              ("Driving and manipulating need the robot to be localised; it may lose its localisation while driving.",)),
        Skill("up", "action", "move the head up.", ("The head must be up to drive.",)),
        Skill("down", "action", "move the head down.", ("The head must be down to pick or place.",)),
        _arm("tuck", "tuck the arm into its travel pose"),
        _arm("stretch", "stretch the arm out"),
        _arm("all_up", "raise the arm"),
        _arm("all_down", "lower the arm"),
        _move("move_pick0", "the pick pose in front of pick table 0"),
        _move("move_pick1", "the pick pose in front of pick table 1"),
        _move("move_pick2", "the pick pose in front of pick table 2"),
        _move("move_place", "the place pose in front of the place table"),
        _move("move_pick_s", "the pick pose in front of pick table 0 by a longer, safe path",
              ("The safe path never fails but is 15 m longer.",)),
        _move("move_place_s", "the place pose by a longer, safe path", ("The safe path never fails but is 15 m longer.",)),
        *(_move(f"move_rand_{i}", f"waypoint {i} in the office") for i in range(1, 10)),
        _move("move_spawn", "the robot's start position"),
        _move("move_origin", "the origin of the map"),
        Skill("pick", "action", "pick up the cube in front of the robot.", (_PICK,)),
        Skill("place", "action", "put the held cube down on the table in front of the robot.", (_PLACE,)),
        Skill("have_block?", "condition", "the robot is holding the cube."),
        Skill("cube0_placed?", "condition", "the cube is on the place table."),
        Skill("cube1_placed?", "condition", "cube 1 is on the place table."),
        Skill("cube2_placed?", "condition", "cube 2 is on the place table."),
        Skill("task_done?", "condition", "the whole task is completed."),
        Skill("localised?", "condition", "the robot knows where it is."),
        Skill("tucked?", "condition", "the arm is tucked."),
        Skill("table0_visited?", "condition", "the robot has already tried to pick at pick table 0."),
        Skill("table1_visited?", "condition", "the robot has already tried to pick at pick table 1."),
        Skill("table2_visited?", "condition", "the robot has already tried to pick at pick table 2."),
    )
}

WORLD_FACTS = (
    "At the start the robot is not localised, its head is down, its arm is stretched out, and it stands far from all tables.",
    "Every skill takes time, and a smaller tree that finishes sooner is better.",
)

_MINIMAL = {
    1: ["localise", "up", "down", "tuck", "move_pick0", "move_place", "pick", "place",
        "have_block?", "cube0_placed?", "task_done?"],
    2: ["localise", "up", "down", "tuck", "move_pick0", "move_pick1", "move_pick2", "move_place", "pick", "place",
        "have_block?", "cube0_placed?", "task_done?", "table0_visited?", "table1_visited?", "table2_visited?"],
    3: ["localise", "up", "down", "tuck", "move_pick0", "move_pick1", "move_pick2", "move_place", "pick", "place",
        "have_block?", "cube0_placed?", "cube1_placed?", "cube2_placed?", "task_done?"],
}
#: the benchmark's non-essential behaviours (decision recorded in docs/office-world.md)
NOISE7 = ["localised?", "tucked?", "stretch", "all_up", "all_down", "move_spawn", "move_origin"]
NOISE14 = NOISE7 + [f"move_rand_{i}" for i in range(1, 8)]
SAFE = ["move_pick_s", "move_place_s"]

SKILL_SETS = ("minimal", "noise7", "noise14", "safe", "all")


def office_catalogue(scenario: int, skills: str = "minimal") -> SkillCatalogue:
    """The skill set ``skills`` of ``scenario`` (1, 2 or 3)."""
    if scenario not in _MINIMAL:
        raise ConfigError(f"office world: scenario must be 1, 2 or 3, not {scenario!r}")
    extra = {"minimal": [], "noise7": NOISE7, "noise14": NOISE14, "safe": SAFE}
    if skills == "all":
        names = list(ALL_SKILLS)
    elif skills in extra:
        names = _MINIMAL[scenario] + extra[skills]
    else:
        raise UnknownNameError("office skill set", skills, SKILL_SETS)
    wanted = set(names)
    return SkillCatalogue(tuple(s for s in ALL_SKILLS.values() if s.name in wanted), WORLD_FACTS)
