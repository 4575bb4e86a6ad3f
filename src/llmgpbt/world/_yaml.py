"""Skill catalogues in YAML (or JSON): ``load_catalogue(path)``.

Format (docs/worlds.md)::

    facts:                       # optional: world-level sentences for the detailed prompt
      - At the start the door is closed.
    skills:
      - name: open_door
        kind: action             # action | condition (condition names end with '?')
        description: open the door.
        facts: [The door must be unlocked.]

A catalogue-only world's file (docs/worlds.md, ``_declarative.py``) adds an
effect model to the same format (``initial``, ``goal``, ``requires``,
``effects``, ...); it is also a valid catalogue.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from .._errors import ConfigError, LlmgpbtError, did_you_mean
from ..bt import SkillCatalogue

__all__ = ["load_catalogue", "catalogue_from_data", "catalogue_from_yaml", "catalogue_to_yaml", "parse_yaml",
           "resolve_path"]

_KEYS = {"name", "kind", "description", "facts"}
#: keys of a catalogue-only world's effect model (docs/worlds.md): a world file is also a catalogue
MODEL_SKILL_KEYS = {"requires", "effects", "p_fail", "seconds", "reads"}
MODEL_TOP_KEYS = {"world", "description", "task", "robot", "initial", "goal", "weights", "reference"}


def _yaml():
    try:
        import yaml
    except ImportError:  # pragma: no cover
        raise ConfigError("reading skill catalogues in YAML needs PyYAML (pip install pyyaml)") from None
    return yaml


def parse_yaml(text: str, source: str) -> Any:
    """YAML (or JSON) text as data; a syntax error names ``source`` and the line."""
    yaml = _yaml()
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{source}:{where}: not valid YAML ({getattr(exc, 'problem', exc)})") from None


def _check_skill_entry(i: int, item: Any, source: str) -> dict:
    if not isinstance(item, dict):
        raise ConfigError(f"skill catalogue {source}: skills[{i}] is not a mapping")
    known = _KEYS | MODEL_SKILL_KEYS
    extra = set(item) - known
    if extra:
        k = sorted(extra)[0]
        raise ConfigError(f"skill catalogue {source}: skills[{i}] ({item.get('name')!r}): unknown key {k!r}"
                          f"{did_you_mean(k, known)}")
    if "description" not in item:
        raise ConfigError(f"skill catalogue {source}: skills[{i}] ({item.get('name')!r}) has no description")
    entry = {k: v for k, v in item.items() if k in _KEYS}
    if isinstance(entry.get("facts"), str):
        entry["facts"] = [entry["facts"]]
    label = f"skill catalogue {source}: skills[{i}] ({item.get('name')!r})"
    for key in ("name", "kind", "description"):
        if key in entry and not isinstance(entry[key], str):
            raise ConfigError(f"{label}: {key} must be a text, not {entry[key]!r}")
    facts = entry.get("facts", [])
    if not isinstance(facts, list) or not all(isinstance(f, str) for f in facts):
        raise ConfigError(f"{label}: facts must be a text or a list of texts, not {facts!r}")
    return entry


def catalogue_from_data(data: Any, source: str = "<text>") -> SkillCatalogue:
    """A catalogue from parsed YAML data; errors name ``source`` and the offending entry."""
    if not isinstance(data, dict) or not isinstance(data.get("skills"), list):
        raise ConfigError(f"skill catalogue {source}: expected a mapping with a 'skills' list")
    unknown_top = set(data) - {"skills", "facts"} - MODEL_TOP_KEYS
    if unknown_top:
        k = sorted(unknown_top)[0]
        raise ConfigError(f"skill catalogue {source}: unknown key {k!r}"
                          f"{did_you_mean(k, {'skills', 'facts'} | MODEL_TOP_KEYS)}; known: skills, facts "
                          f"(and a world's {', '.join(sorted(MODEL_TOP_KEYS))})")
    skills = [_check_skill_entry(i, item, source) for i, item in enumerate(data["skills"])]
    facts = data.get("facts", [])
    if isinstance(facts, str):
        facts = [facts]
    if not isinstance(facts, list) or not all(isinstance(f, str) for f in facts):
        raise ConfigError(f"skill catalogue {source}: facts must be a text or a list of texts, not {facts!r}")
    try:
        return SkillCatalogue.from_dict({"skills": skills, "facts": facts})
    except LlmgpbtError as exc:
        raise ConfigError(f"skill catalogue {source}: {exc}") from None


def catalogue_from_yaml(text: str, source: str = "<text>") -> SkillCatalogue:
    """A catalogue from YAML text; errors name ``source`` and the offending entry."""
    return catalogue_from_data(parse_yaml(text, f"skill catalogue {source}"), source)


def resolve_path(path: "str | Path", base: "str | Path | None", depth: int = 2) -> Path:
    """``path`` itself when absolute; else relative to ``base`` (a file or a folder) or to the calling module's file.

    Without a base and outside a module file (an interactive session), relative to the current folder.
    """
    p = Path(path)
    if p.is_absolute():
        return p
    if base is None:
        caller = sys._getframe(depth).f_globals.get("__file__")
        if not caller:
            return p
        base = caller
    b = Path(base)
    return (b if b.is_dir() else b.parent) / p


def read_text(p: Path, what: str) -> str:
    try:
        return p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{what} {p}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None


def load_catalogue(path: "str | Path", base: "str | Path | None" = None) -> SkillCatalogue:
    """Read a skill catalogue from a ``.yaml``/``.yml`` (or ``.json``) file.

    A relative ``path`` is relative to ``base`` (a file or folder) or, without
    one, to the file of the module calling ``load_catalogue`` (so a world
    module finds the catalogue beside it whatever the current folder).
    """
    p = resolve_path(path, base)
    return catalogue_from_yaml(read_text(p, "skill catalogue"), str(p))  # JSON is YAML


def catalogue_to_yaml(catalogue: SkillCatalogue) -> str:
    return _yaml().safe_dump(catalogue.to_dict(), sort_keys=False, allow_unicode=True, width=100)
