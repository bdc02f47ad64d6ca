"""Build the optional C kernel of the token game; petrikit works without it (slower)."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "petrikit.core.petri._tokengame",
            ["src/petrikit/core/petri/_tokengame.c"],
            extra_compile_args=["-O3"],
            optional=True,
        )
    ]
)
