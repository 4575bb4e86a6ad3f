"""The office pick-and-place benchmark world."""

from ._catalogue import ALL_SKILLS, SKILL_SETS, WORLD_FACTS, office_catalogue
from ._geometry import PROFILES, FailureProfile
from ._world import TABLE2_WEIGHTS, OfficeWorld, parse_profile

__all__ = ["ALL_SKILLS", "FailureProfile", "OfficeWorld", "PROFILES", "SKILL_SETS", "TABLE2_WEIGHTS", "WORLD_FACTS",
           "office_catalogue", "parse_profile"]
