"""The paper's experiments: LLM-GP-BT against GP-BT, failure profiles, population sizes."""

from ._experiment import run_experiments
from ._report import reach_threshold, working_threshold, write_report
from ._runner import load_result, run_all
from ._stats import Curve, episodes_to_reach, mann_whitney, mean_curve
from ._suite import EXPERIMENTS, Arm, Experiment, RunSpec, build_experiment

__all__ = ["Arm", "Curve", "EXPERIMENTS", "Experiment", "RunSpec", "build_experiment", "episodes_to_reach",
           "load_result", "mann_whitney", "mean_curve", "reach_threshold", "run_all", "working_threshold", "run_experiments",
           "write_report"]
