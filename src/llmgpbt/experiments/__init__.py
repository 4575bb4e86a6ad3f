"""Experiments: the paper's three (LLM-GP-BT against GP-BT, failure profiles, population sizes) and exp4,
the refinement search against the paper's GP; runs (resumable, parallel), statistics, reports."""

from ._beyond import REEVALUATE_EPISODES, near_optimum, write_beyond_report
from ._check import Reevaluation, reevaluate
from ._experiment import run_experiments
from ._report import reach_threshold, working_threshold, write_report
from ._run import execute_run, task_for
from ._runner import load_result, run_all
from ._stats import Curve, episodes_to_reach, mann_whitney, mean_curve
from ._suite import (
    EXP4_CASES,
    EXPERIMENT_HELP,
    EXPERIMENTS,
    PAPER_EXPERIMENTS,
    Arm,
    Experiment,
    RunSpec,
    build_experiment,
    case_name,
    parse_cases,
)

__all__ = ["Arm", "Curve", "EXP4_CASES", "EXPERIMENTS", "EXPERIMENT_HELP", "Experiment", "PAPER_EXPERIMENTS",
           "REEVALUATE_EPISODES", "Reevaluation", "RunSpec", "build_experiment", "case_name", "episodes_to_reach",
           "execute_run", "load_result", "mann_whitney", "mean_curve", "near_optimum", "parse_cases",
           "reach_threshold", "reevaluate", "run_all", "run_experiments", "task_for", "working_threshold",
           "write_beyond_report", "write_report"]
