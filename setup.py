"""Build the optional C kernels (token game, state space, PNML scanner); petrikit works
without them.

A failed kernel build leaves a working, slower petrikit (it says so at first use).
``PETRIKIT_REQUIRE_KERNELS=1`` makes a failed build an error instead: the Linux and
macOS wheel builds (cibuildwheel, see pyproject.toml) set it, so none of those ships
without its kernels.  The kernels need GCC or Clang (their builtins); the Windows
wheels are built without them and run the Python engines.
"""

import os

from setuptools import Extension, setup

required = os.environ.get("PETRIKIT_REQUIRE_KERNELS", "") not in ("", "0")

setup(
    ext_modules=[
        Extension(
            "petrikit.core.petri._tokengame",
            ["src/petrikit/core/petri/_tokengame.c"],
            extra_compile_args=["-O3"],
            optional=not required,
        ),
        Extension(
            "petrikit.analysis._statespace",
            ["src/petrikit/analysis/_statespace.c"],
            depends=["src/petrikit/analysis/_statespace_threads.h",
                     "src/petrikit/analysis/_statespace_batch.h"],
            extra_compile_args=["-O3"],
            optional=not required,
        ),
        Extension(
            "petrikit.analysis._mdd",
            ["src/petrikit/analysis/_mdd.c"],
            extra_compile_args=["-O3"],
            optional=not required,
        ),
        Extension(
            "petrikit.io._pnmlscan",
            ["src/petrikit/io/_pnmlscan.c"],
            extra_compile_args=["-O3"],
            optional=not required,
        ),
    ]
)
