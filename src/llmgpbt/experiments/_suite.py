"""The paper's three experiments as arms of run specifications."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, replace

from .._errors import UnknownNameError

__all__ = ["RunSpec", "Arm", "Experiment", "build_experiment", "EXPERIMENTS"]

METHODS = ("gp-bt", "llm-gp-bt")
_LLM_FIELDS = ("prompt", "provider", "responses", "model", "base_url", "threshold", "fill")


@dataclass(frozen=True)
class RunSpec:
    """Everything that determines one GP run (its result is a function of this)."""

    method: str
    scenario: int = 1
    profile: str = "deterministic"
    population: int = 30
    generations: int = 8000
    seed: int = 0
    prompt: str = "detailed"
    provider: str = "replay"
    responses: str | None = None
    model: str | None = None
    base_url: str | None = None
    threshold: str = "none"
    fill: str = "mutate"
    world: str = "office"

    def key(self) -> str:
        """A stable name for the run's folder: readable prefix + hash of every field that matters.

        A GP-BT run does not depend on the LLM settings: they are left out, so
        the GP-BT arms of the prompt variants share their runs.
        """
        fields = asdict(self)
        if self.method == "gp-bt":
            for name in _LLM_FIELDS:
                fields.pop(name)
        blob = json.dumps(fields, sort_keys=True).encode()
        digest = hashlib.sha256(blob).hexdigest()[:10]
        llm = f"-{self.prompt}" if self.method == "llm-gp-bt" else ""
        return f"{self.method}{llm}-s{self.scenario}-{self.profile}-p{self.population}-g{self.generations}-seed{self.seed}-{digest}"

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Arm:
    """One line of a figure: a method in a setting, run with several seeds."""

    label: str
    spec: RunSpec

    def runs(self, n: int, first_seed: int = 0) -> list[RunSpec]:
        return [replace(self.spec, seed=first_seed + i) for i in range(n)]


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    #: groups of arms compared against each other (one figure and table each)
    panels: tuple[tuple[str, tuple[Arm, ...]], ...]


def build_experiment(name: str, base: RunSpec) -> Experiment:
    """``exp1``/``exp2``/``exp3`` with the common settings in ``base``."""
    gp = replace(base, method="gp-bt")
    llm = replace(base, method="llm-gp-bt")
    if name == "exp1":
        panels = tuple(
            (f"Scenario {s}", (Arm("GP-BT", replace(gp, scenario=s)), Arm("LLM-GP-BT", replace(llm, scenario=s))))
            for s in (1, 2)
        )
        return Experiment("exp1", "LLM-GP-BT against GP-BT (the paper's Fig. 4)", panels)
    if name == "exp2":
        profiles = ("deterministic", "stochastic-1", "stochastic-2", "stochastic-3")
        by_method = tuple(
            (label, tuple(Arm(p, replace(spec, profile=p)) for p in profiles))
            for label, spec in (("GP-BT", gp), ("LLM-GP-BT", llm))
        )
        # the same runs again, the two methods side by side in each profile
        by_profile = tuple(
            (f"Profile {p}", (Arm("GP-BT", replace(gp, profile=p)), Arm("LLM-GP-BT", replace(llm, profile=p))))
            for p in profiles
        )
        panels = by_method + by_profile
        return Experiment("exp2", f"Deterministic and stochastic failure profiles, scenario {base.scenario} (Figs. 7, 8)", panels)
    if name == "exp3":
        arms = (Arm("GP-BT, population 30", replace(gp, population=30)),) + tuple(
            Arm(f"LLM-GP-BT, population {n}", replace(llm, population=n)) for n in (30, 20, 15)
        )
        return Experiment("exp3", f"Initial population size, scenario {base.scenario} (Fig. 9)", (("Population", arms),))
    raise UnknownNameError("experiment", name, EXPERIMENTS + ("all",))


EXPERIMENTS = ("exp1", "exp2", "exp3")
