"""Skill catalogues in YAML (or JSON): ``load_catalogue(path)``.

Format (docs/worlds.md)::

    facts:                       # optional: world-level sentences for the detailed prompt
      - At the start the door is closed.
    skills:
      - name: open_door
        kind: action             # action | condition (condition names end with '?')
        description: open the door.
        facts: [The door must be unlocked.]
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._errors import ConfigError, LlmgpbtError
from ..bt import SkillCatalogue

__all__ = ["load_catalogue", "catalogue_from_yaml", "catalogue_to_yaml"]

_KEYS = {"name", "kind", "description", "facts"}


def _yaml():
    try:
        import yaml
    except ImportError:  # pragma: no cover
        raise ConfigError("reading skill catalogues in YAML needs PyYAML (pip install pyyaml)") from None
    return yaml


def catalogue_from_yaml(text: str, source: str = "<text>") -> SkillCatalogue:
    """A catalogue from YAML text; errors name ``source`` and the offending entry."""
    yaml = _yaml()
    try:
        data: Any = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"skill catalogue {source}:{where}: not valid YAML ({getattr(exc, 'problem', exc)})") from None
    if not isinstance(data, dict) or not isinstance(data.get("skills"), list):
        raise ConfigError(f"skill catalogue {source}: expected a mapping with a 'skills' list")
    unknown_top = set(data) - {"skills", "facts", "world", "description"}
    if unknown_top:
        raise ConfigError(f"skill catalogue {source}: unknown keys {sorted(unknown_top)}; known: skills, facts")
    for i, item in enumerate(data["skills"]):
        if not isinstance(item, dict):
            raise ConfigError(f"skill catalogue {source}: skills[{i}] is not a mapping")
        extra = set(item) - _KEYS
        if extra:
            from .._errors import did_you_mean

            k = sorted(extra)[0]
            raise ConfigError(f"skill catalogue {source}: skills[{i}] ({item.get('name')!r}): unknown key {k!r}"
                              f"{did_you_mean(k, _KEYS)}")
        if "description" not in item:
            raise ConfigError(f"skill catalogue {source}: skills[{i}] ({item.get('name')!r}) has no description")
        if isinstance(item.get("facts"), str):
            item["facts"] = [item["facts"]]
    try:
        return SkillCatalogue.from_dict(data)
    except LlmgpbtError as exc:
        raise ConfigError(f"skill catalogue {source}: {exc}") from None


def load_catalogue(path: "str | Path") -> SkillCatalogue:
    """Read a skill catalogue from a ``.yaml``/``.yml`` (or ``.json``) file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"skill catalogue {p}: cannot read ({exc.strerror or exc})") from None
    return catalogue_from_yaml(text, str(p))  # JSON is YAML


def catalogue_to_yaml(catalogue: SkillCatalogue) -> str:
    return _yaml().safe_dump(catalogue.to_dict(), sort_keys=False, allow_unicode=True, width=100)
