"""Skill catalogues: the one manifest of a robot's skills.

A catalogue drives everything that needs to know the skills: validation
("is this a known node?"), the GP's random nodes, the LLM prompt and
grammar, the BehaviorTree.CPP ``TreeNodesModel``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Literal

from .._errors import ConfigError, UnknownNameError, did_you_mean
from ._tree import is_condition_name

__all__ = ["Skill", "SkillCatalogue"]

Kind = Literal["action", "condition"]


@dataclass(frozen=True)
class Skill:
    """One leaf node a robot offers.

    ``facts`` are sentences for the detailed prompt (preconditions, side
    effects); ``description`` is the one-line summary of the minimal prompt.
    """

    name: str
    kind: Kind
    description: str
    facts: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in ("action", "condition"):
            raise ConfigError(f"skill {self.name!r}: kind must be 'action' or 'condition', not {self.kind!r}")
        if not self.name or any(c.isspace() or c in "()[],'\"" for c in self.name):
            raise ConfigError(f"skill name {self.name!r}: must be non-empty, without spaces, brackets, commas or quotes")
        if (self.kind == "condition") != is_condition_name(self.name):
            raise ConfigError(
                f"skill {self.name!r}: condition names end with '?' and action names do not"
            )


@dataclass(frozen=True)
class SkillCatalogue:
    """An ordered set of skills plus world-level facts for the prompt."""

    skills: tuple[Skill, ...]
    facts: tuple[str, ...] = ()
    _by_name: dict[str, Skill] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_name: dict[str, Skill] = {}
        for s in self.skills:
            if s.name in by_name:
                raise ConfigError(f"skill {s.name!r} appears twice in the catalogue")
            by_name[s.name] = s
        object.__setattr__(self, "skills", tuple(self.skills))
        object.__setattr__(self, "facts", tuple(self.facts))
        object.__setattr__(self, "_by_name", by_name)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.skills)

    @property
    def actions(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.skills if s.kind == "action")

    @property
    def conditions(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.skills if s.kind == "condition")

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __iter__(self):
        return iter(self.skills)

    def __len__(self) -> int:
        return len(self.skills)

    def __getitem__(self, name: str) -> Skill:
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownNameError("skill", name, self._by_name) from None

    def suggest(self, name: str) -> str:
        """' (did you mean `x`?)' for a misspelt skill name, else ''."""
        return did_you_mean(name, self._by_name)

    def subset(self, names: Iterable[str]) -> "SkillCatalogue":
        """The catalogue restricted to ``names`` (in catalogue order)."""
        wanted = set(names)
        for n in wanted:
            self[n]  # raises with a suggestion
        return SkillCatalogue(tuple(s for s in self.skills if s.name in wanted), self.facts)

    def to_dict(self) -> dict:
        return {
            "facts": list(self.facts),
            "skills": [
                {"name": s.name, "kind": s.kind, "description": s.description, "facts": list(s.facts)}
                for s in self.skills
            ],
        }

    @classmethod
    def from_dict(cls, data: dict) -> "SkillCatalogue":
        """Build from ``{"skills": [{"name", "kind", "description", "facts"}], "facts": [...]}``."""
        if not isinstance(data, dict) or not isinstance(data.get("skills"), list):
            raise ConfigError("a skill catalogue is a mapping with a 'skills' list")
        skills = []
        for i, item in enumerate(data["skills"]):
            if not isinstance(item, dict) or "name" not in item or "kind" not in item:
                raise ConfigError(f"skills[{i}]: expected a mapping with 'name', 'kind' and 'description'")
            skills.append(
                Skill(
                    name=str(item["name"]),
                    kind=item["kind"],
                    description=str(item.get("description", "")),
                    facts=tuple(str(f) for f in item.get("facts", ())),
                )
            )
        return cls(tuple(skills), tuple(str(f) for f in data.get("facts", ())))
