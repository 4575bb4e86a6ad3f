"""The experiment runner on a local Ray instance gives the same results as the serial runner."""

import json

import pytest

ray = pytest.importorskip("ray")

from llmgpbt.experiments import RunSpec, run_all  # noqa: E402


def test_ray_runner_equals_serial(tmp_path):
    specs = [RunSpec(method="gp-bt", generations=10, population=6, seed=s) for s in (0, 1)]
    serial = run_all(specs, tmp_path / "serial", log=lambda m: None)
    try:
        on_ray = run_all(specs, tmp_path / "ray", ray_address="local", log=lambda m: None)
    finally:
        ray.shutdown()
    for s in specs:
        a, b = serial[s.key()], on_ray[s.key()]
        assert a["curve"] == b["curve"] and a["best_tree"] == b["best_tree"]
        assert json.loads((tmp_path / "ray" / s.key() / "result.json").read_text())["finished"]
