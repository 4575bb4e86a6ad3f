import math

import numpy as np
import pytest

from llmgpbt.experiments import Curve, episodes_to_reach, mann_whitney, mean_curve
from llmgpbt.experiments._stats import summarise_arm


def test_best_so_far_is_a_step_function_of_episodes():
    c = Curve((10, 20, 40), (-100.0, -50.0, -60.0))
    got = c.best_at(np.array([5, 10, 15, 20, 39, 40, 100]))
    assert np.isnan(got[0])
    assert list(got[1:]) == [-100, -100, -50, -50, -50, -50]  # never decreases


def test_mean_curve_over_runs():
    a = Curve((0, 10), (-10.0, -2.0))
    b = Curve((0, 10), (-20.0, -4.0))
    grid, mean, low, high = mean_curve([a, b], points=3)
    assert list(grid) == [0, 5, 10]
    assert list(mean) == [-15, -15, -3]
    assert all(low <= mean) and all(mean <= high)


def test_episodes_to_reach():
    c = Curve((5, 9, 30), (-40.0, -16.0, -15.0))
    assert episodes_to_reach(c, -15.5) == 30
    assert episodes_to_reach(c, -50) == 5
    assert episodes_to_reach(c, -1) is None


def test_summary_and_test():
    s = summarise_arm([-15.0, -16.0, -20.0], [True, False, False], [100, None, 300], [1000, 1000, 1000])
    assert s.final_mean == pytest.approx(-17.0)
    assert s.success_rate == pytest.approx(1 / 3)
    assert s.never_reached == 1 and s.reach_median == 200
    u, p = mann_whitney([1, 2, 3, 4, 5], [6, 7, 8, 9, 10])
    assert u == 0 and p < 0.02
    assert mann_whitney([1, 1], [1, 1]) == (2.0, 1.0)
    assert all(math.isnan(x) for x in mann_whitney([1], [2, 3]))
