"""The Ray backend against a local Ray instance (skipped where Ray is not installed)."""

import os
from pathlib import Path

import pytest

import llmgpbt

from _toy import NODES, toy_fitness
from llmgpbt.gp import GPParams, NodeSet, evolve

ray = pytest.importorskip("ray")


def test_ray_map_equals_serial():
    from llmgpbt.gp import RayMap

    params = GPParams(population=10, generations=5)
    nodes = NodeSet(*NODES)
    serial = evolve(None, toy_fitness, params=params, rng=4, nodes=nodes)
    here = str(Path(__file__).resolve().parent)
    src = str(Path(llmgpbt.__file__).resolve().parents[1])
    env = {"env_vars": {"PYTHONPATH": os.pathsep.join([here, src])}}
    with RayMap(workers=2, runtime_env=env) as rmap:
        par = evolve(None, toy_fitness, params=params, rng=4, nodes=nodes, map=rmap)
    assert par.population == serial.population and par.fitness == serial.fitness
