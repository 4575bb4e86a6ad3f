"""Builds the compiled office-world evaluator (a plain C extension)."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "llmgpbt.world.office._fast",
            sources=["src/llmgpbt/world/office/_fast.c"],
            # no FMA contraction: the C and Python engines must round alike
            extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"],
        )
    ]
)
