"""Build the optional C kernels (token game, state space); petrikit works without them."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "petrikit.core.petri._tokengame",
            ["src/petrikit/core/petri/_tokengame.c"],
            extra_compile_args=["-O3"],
            optional=True,
        ),
        Extension(
            "petrikit.analysis._statespace",
            ["src/petrikit/analysis/_statespace.c"],
            extra_compile_args=["-O3"],
            optional=True,
        ),
    ]
)
