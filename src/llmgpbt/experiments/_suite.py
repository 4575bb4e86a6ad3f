"""The experiments as arms of run specifications: the paper's three (exp1-3) and exp4, beyond the paper."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, replace

from .._errors import ConfigError, UnknownNameError

__all__ = ["RunSpec", "Arm", "Experiment", "build_experiment", "EXPERIMENTS", "PAPER_EXPERIMENTS",
           "EXPERIMENT_HELP", "METHODS", "SEARCHES", "EXP4_CASES", "case_name", "parse_cases", "expand_names"]

#: how the initial population is made: random trees (GP-BT) or LLM trees (LLM-GP-BT)
METHODS = ("gp-bt", "llm-gp-bt")
#: the search run on it: the paper's GP or the refinement search
SEARCHES = ("paper", "refine")
_LLM_FIELDS = ("prompt", "provider", "responses", "model", "base_url", "threshold", "fill")

#: what each experiment is (``llmgpbt experiment NAME --help``)
EXPERIMENT_HELP = {
    "exp1": "LLM-GP-BT against GP-BT in scenarios 1 and 2, deterministic profile (the paper's Fig. 4).",
    "exp2": "LLM-GP-BT and GP-BT under the deterministic and stochastic-1/2/3 failure profiles, "
            "one scenario (--scenario, default 1; the paper's Figs. 7 and 8).",
    "exp3": "LLM-GP-BT with initial populations of 30, 20 and 15 trees against GP-BT, one scenario "
            "(--scenario; the paper's Fig. 9).",
    "exp4": "Beyond the paper: the refinement search (method refine) against the paper's LLM-GP-BT and GP-BT, "
            "same seeds: scenarios 1 and 2 deterministic from the detailed and the minimal recorded answers and "
            "from random trees, and scenario 1 under stochastic-1/2/3 (detailed answers).  Curves against "
            "episodes on a log axis, episodes to the thresholds -15.11 / -21.5 (and the paper's -15.5 / -25), "
            "the returned trees re-evaluated on 1000 fresh episodes, Mann-Whitney tests.",
}
PAPER_EXPERIMENTS = ("exp1", "exp2", "exp3")
EXPERIMENTS = PAPER_EXPERIMENTS + ("exp4",)

#: exp4's cases: (scenario, profile, start); start = a prompt variant of the recorded answers or "random"
EXP4_CASES = (
    (1, "deterministic", "detailed"), (1, "deterministic", "minimal"), (1, "deterministic", "random"),
    (2, "deterministic", "detailed"), (2, "deterministic", "minimal"), (2, "deterministic", "random"),
    (1, "stochastic-1", "detailed"), (1, "stochastic-2", "detailed"), (1, "stochastic-3", "detailed"),
)


def case_name(case: "tuple[int, str, str]") -> str:
    """The name of an exp4 case on the command line: ``s1-stochastic-2-detailed``."""
    scenario, profile, start = case
    return f"s{scenario}-{profile}-{start}"


def parse_cases(text: str) -> "tuple[tuple[int, str, str], ...]":
    """exp4 cases from a comma-separated list of :func:`case_name` names (``all``: every case)."""
    known = {case_name(c): c for c in EXP4_CASES}
    out = []
    for name in (n.strip() for n in text.split(",")):
        if name == "all":
            out += [c for c in EXP4_CASES if c not in out]
        elif name not in known:
            raise UnknownNameError("exp4 case", name, tuple(known) + ("all",))
        elif known[name] not in out:
            out.append(known[name])
    if not out:
        raise ConfigError("no exp4 case given: expected names such as s1-deterministic-detailed, or all")
    return tuple(out)


@dataclass(frozen=True)
class RunSpec:
    """Everything that determines one run (its result is a function of this).

    ``method``: the initial population (``gp-bt`` random trees, ``llm-gp-bt``
    the LLM's trees); ``search``: ``paper`` (the published GP, ``generations``
    generations) or ``refine`` (the refinement search, stopped by its own
    default budget or by ``budget`` episodes).
    """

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
    search: str = "paper"
    budget: int | None = None

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"run method must be one of {', '.join(METHODS)}, not {self.method!r}")
        if self.search not in SEARCHES:
            raise ConfigError(f"run search must be one of {', '.join(SEARCHES)}, not {self.search!r}")

    def key(self) -> str:
        """A stable name for the run's folder: readable prefix + hash of every field that matters.

        A GP-BT run does not depend on the LLM settings: they are left out, so
        the GP-BT arms of the prompt variants share their runs.  The fields
        added after the paper's experiments (``search``, ``budget``) are left
        out at their defaults, so exp4's paper arms are exp1-3's runs.
        """
        fields = asdict(self)
        if self.method == "gp-bt":
            for name in _LLM_FIELDS:
                fields.pop(name)
        if self.search == "paper" and self.budget is None:
            fields.pop("search")
            fields.pop("budget")
        else:
            fields.pop("generations")  # the refinement search has no generations setting
        blob = json.dumps(fields, sort_keys=True).encode()
        digest = hashlib.sha256(blob).hexdigest()[:10]
        llm = f"-{self.prompt}" if self.method == "llm-gp-bt" else ""
        if self.search == "paper" and self.budget is None:
            return (f"{self.method}{llm}-s{self.scenario}-{self.profile}-p{self.population}-g{self.generations}"
                    f"-seed{self.seed}-{digest}")
        budget = "default" if self.budget is None else str(self.budget)
        return (f"{self.search}-{self.method}{llm}-s{self.scenario}-{self.profile}-p{self.population}-b{budget}"
                f"-seed{self.seed}-{digest}")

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
    #: which report: "paper" (exp1-3) or "beyond" (exp4)
    kind: str = "paper"


def expand_names(names: "tuple[str, ...] | list[str]") -> tuple[str, ...]:
    """The experiments named, ``all`` standing for the paper's three; in order, each once."""
    out: list[str] = []
    for n in names:
        for name in (PAPER_EXPERIMENTS if n == "all" else (n,)):
            if name not in EXPERIMENTS:
                raise UnknownNameError("experiment", name, EXPERIMENTS + ("all",))
            if name not in out:
                out.append(name)
    return tuple(out)


def _exp1(gp: RunSpec, llm: RunSpec) -> Experiment:
    panels = tuple(
        (f"Scenario {s}", (Arm("GP-BT", replace(gp, scenario=s)), Arm("LLM-GP-BT", replace(llm, scenario=s))))
        for s in (1, 2)
    )
    return Experiment("exp1", "LLM-GP-BT against GP-BT (the paper's Fig. 4)", panels)


def _exp2(gp: RunSpec, llm: RunSpec, scenario: int) -> Experiment:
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
    return Experiment("exp2", f"Deterministic and stochastic failure profiles, scenario {scenario} (Figs. 7, 8)",
                      by_method + by_profile)


def _exp3(gp: RunSpec, llm: RunSpec, scenario: int) -> Experiment:
    arms = (Arm("GP-BT, population 30", replace(gp, population=30)),) + tuple(
        Arm(f"LLM-GP-BT, population {n}", replace(llm, population=n)) for n in (30, 20, 15)
    )
    return Experiment("exp3", f"Initial population size, scenario {scenario} (Fig. 9)", (("Population", arms),))


def exp4_panel(base: RunSpec, scenario: int, profile: str, start: str) -> tuple[str, tuple[Arm, ...]]:
    """One exp4 case: refine against the paper's GP from the same start, and GP-BT."""
    setting = replace(base, scenario=scenario, profile=profile, search="paper", budget=None)
    gp = replace(setting, method="gp-bt")
    refine = replace(setting, search="refine", budget=base.budget)
    if start == "random":
        arms = (Arm("refine, random trees", replace(refine, method="gp-bt")), Arm("GP-BT (paper)", gp))
        title = "random initial trees"
    else:
        llm = replace(setting, method="llm-gp-bt", prompt=start)
        arms = (Arm(f"refine, {start} answers", replace(refine, method="llm-gp-bt", prompt=start)),
                Arm("LLM-GP-BT (paper)", llm), Arm("GP-BT (paper)", gp))
        title = f"{start} answers"
    return f"S{scenario} {profile}, {title}", arms


def _exp4(base: RunSpec, cases: "tuple[tuple[int, str, str], ...]") -> Experiment:
    panels = tuple(exp4_panel(base, s, p, start) for s, p, start in cases)
    return Experiment("exp4", "Beyond the paper: the refinement search against the paper's GP", panels, kind="beyond")


def build_experiment(name: str, base: RunSpec, cases: "tuple[tuple[int, str, str], ...]" = EXP4_CASES) -> Experiment:
    """``exp1``-``exp4`` with the common settings in ``base`` (``cases``: exp4's, default :data:`EXP4_CASES`)."""
    paper = replace(base, search="paper", budget=None)  # exp1-3 run the paper's GP, whatever exp4's settings
    gp = replace(paper, method="gp-bt")
    llm = replace(paper, method="llm-gp-bt")
    if name == "exp1":
        return _exp1(gp, llm)
    if name == "exp2":
        return _exp2(gp, llm, base.scenario)
    if name == "exp3":
        return _exp3(gp, llm, base.scenario)
    if name == "exp4":
        return _exp4(base, cases)
    raise UnknownNameError("experiment", name, EXPERIMENTS + ("all",))
