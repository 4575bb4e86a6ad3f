"""Fitness of behaviour trees: eq. 1 of the paper with configurable weights."""

from ._fitness import Evaluator, FitnessResult, Weights, cost_of_run, episode_fitness, score_episode

__all__ = ["Evaluator", "FitnessResult", "Weights", "cost_of_run", "episode_fitness", "score_episode"]
