"""The office world object: scenario, failure profile, skill set, evaluator."""

from __future__ import annotations

from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np

from ..._errors import ConfigError, UnknownNameError
from .._protocol import EpisodeResult, Reference, Run, World
from ._catalogue import office_catalogue
from ._codes import encode
from ._geometry import CUBE_SPAWNS, PROFILES, FailureProfile
from ._known import office_reference
from ._reference import run_reference
from ._stream import episode_seed

try:  # the compiled evaluator; the pure-Python reference stands in without it
    from . import _fast  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - only on a broken build
    _fast = None

__all__ = ["OfficeWorld", "parse_profile", "TABLE2_WEIGHTS"]

_TERMS = ("cube_goal_dist", "loc_error", "robot_cube_dist", "elapsed", "failure_pb", "cubes_placed", "holding")

#: the paper's Table 2 (eq. 1): weight and power of each term
TABLE2_WEIGHTS: Mapping[str, Any] = MappingProxyType(
    {
        "nodes": 0.5,
        "terms": {
            "cube_goal_dist": (10.0, 2),
            "loc_error": (1.0, 2),
            "robot_cube_dist": (2.0, 2),
            "elapsed": (0.1, 1),
            "failure_pb": (0.0, 1),
        },
        "incomplete": 300.0,
        "incomplete_rewards": {"cubes_placed": -100.0, "holding": -50.0},
    }
)


_TASKS = {
    1: "Take the cube to the place table and place it there.",
    2: "The cube is on one of the pick tables, but I do not know which one. Bring it to the place table and place it there.",
    3: "Take the three cubes to the place table and place them there.",
}


def parse_profile(profile: "str | FailureProfile | Mapping[str, float]") -> tuple[str, FailureProfile]:
    """A profile by name, as ``custom:p_drop=0.1,p_lost=0.2``, a mapping or an object."""
    if isinstance(profile, FailureProfile):
        return "custom", profile
    if isinstance(profile, Mapping):
        items = dict(profile)
    elif isinstance(profile, str) and profile.startswith("custom:"):
        items = {}
        for part in filter(None, profile[len("custom:"):].split(",")):
            key, sep, value = part.partition("=")
            try:
                items[key.strip()] = float(value)
            except ValueError:
                raise ConfigError(f"profile {profile!r}: expected name=probability pairs, got {part!r}") from None
            if not sep:
                raise ConfigError(f"profile {profile!r}: expected name=probability pairs, got {part!r}")
    elif isinstance(profile, str):
        if profile not in PROFILES:
            raise UnknownNameError("failure profile", profile, list(PROFILES) + ["custom:p_loc=..,p_pick=..,..."])
        return profile, PROFILES[profile]
    else:
        raise ConfigError(f"failure profile: expected a name or a mapping, got {profile!r}")
    fields = FailureProfile.__dataclass_fields__
    for k, v in items.items():
        if k not in fields:
            raise UnknownNameError("failure probability", k, fields)
        if not 0.0 <= float(v) <= 1.0:
            raise ConfigError(f"failure probability {k}={v}: must be within [0, 1]")
    prof = FailureProfile(**{k: float(v) for k, v in items.items()})
    name = next((n for n, p in PROFILES.items() if p == prof), "custom")
    return name, prof


class OfficeWorld(World):
    """The benchmark's office pick-and-place world (rules: docs/specs.md; decisions: docs/office-world.md).

    ``engine`` picks the evaluator: ``"c"`` (compiled, the default when
    built), ``"python"`` (the reference model) or ``"auto"``.
    """

    name = "office"
    #: completes the prompt's "You are the task planner of ..."
    robot_description = ("a mobile manipulator robot (a TIAGo-like robot with a wheeled base, a head camera and "
                         "one arm) working in an office")

    def __init__(self, scenario: int = 1, profile: "str | FailureProfile | Mapping[str, float]" = "deterministic",
                 skills: str = "minimal", engine: str = "auto") -> None:
        try:
            scenario = int(scenario)
        except (TypeError, ValueError):
            raise ConfigError(f"office world: scenario must be 1, 2 or 3, not {scenario!r}") from None
        self.catalogue = office_catalogue(scenario, skills)
        self.profile_name, self.profile = parse_profile(profile)
        if engine not in ("auto", "c", "python"):
            raise UnknownNameError("office engine", engine, ("auto", "c", "python"))
        if engine == "c" and _fast is None:
            raise ConfigError("the compiled office evaluator is not built; reinstall the package or use engine='python'")
        self.engine = "c" if (engine != "python" and _fast is not None) else "python"
        self.scenario = scenario
        if scenario == 2:
            self._cube_sets: tuple[tuple[tuple[float, float, float], ...], ...] = tuple((c,) for c in CUBE_SPAWNS)
        elif scenario == 1:
            self._cube_sets = ((CUBE_SPAWNS[0],),)
        else:
            self._cube_sets = (CUBE_SPAWNS,)
        self._known = frozenset(office_catalogue(scenario, "all").names)
        self._probs = self.profile.as_tuple()
        self.options = MappingProxyType(
            {"scenario": scenario, "profile": self.profile_name, "probabilities": dict(zip(
                ("p_loc", "p_pick", "p_place", "p_drop", "p_lost"), self._probs)), "skills": skills}
        )

    @property
    def default_task(self) -> str:
        """The task of the scenario in plain language (the paper's prompts)."""
        return _TASKS[self.scenario]

    @property
    def known_nodes(self) -> frozenset[str]:
        """Every node this world can simulate (wider than the catalogue offered to planners)."""
        return self._known

    def reference(self) -> Reference:
        """The best known fitness of the scenario and the reference trees (docs/office-world.md)."""
        return office_reference(self.scenario, self.profile.deterministic)

    def render_top_view(self) -> bytes:
        """The office seen from above with the scenario's cubes (PNG)."""
        from ._picture import office_top_view

        return office_top_view(self.scenario)

    def __repr__(self) -> str:
        return f"OfficeWorld(scenario={self.scenario}, profile={self.profile_name!r}, skills={self.options['skills']!r})"

    def default_weights(self) -> Mapping[str, Any]:
        return TABLE2_WEIGHTS

    def run_episode(self, tokens: Sequence[str], rng: np.random.Generator) -> EpisodeResult:
        """Simulate ``tokens`` (a valid tree over this world's skills) once."""
        return self.run_seeded(tokens, episode_seed(rng))

    def run_seeded(self, tokens: Sequence[str], seed: int) -> EpisodeResult:
        """Like :meth:`run_episode`, from an episode seed (the C and Python engines agree draw for draw)."""
        if self.engine == "c":
            raw = _fast.run(encode(tokens), self.scenario, self._probs, seed)
            runs = tuple(
                Run(dict(zip(_TERMS, vals[:7])), bool(vals[7]), int(vals[8])) for vals in raw
            )
        else:
            runs = tuple(
                Run(terms, terms["cube_goal_dist"] == 0, ticks)
                for terms, ticks in run_reference(tuple(tokens), self._cube_sets, self.profile, seed)
            )
        return EpisodeResult(runs)


