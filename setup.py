"""The one thing pyproject.toml cannot yet say in a stable way: the compiled reduction walk.

quatconv/core/_walk.c is the inner loop of keyframe reduction, built against the Python C API with no numpy
headers. -ffp-contract=off: no fused multiply-adds, so the kept keys do not depend on which instructions
the compiler chose (and quatconv/core/_walk_numpy.py can reproduce them). optional=True: without a C compiler
or the Python headers the install still succeeds and reduction runs on quatconv/core/_walk_numpy.py, the same
walk in numpy (the same keys and errors, several times slower; see quatconv/core/walk_backend.py).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "quatconv.core._walk",
            sources=["quatconv/core/_walk.c"],
            extra_compile_args=["-ffp-contract=off"],
            optional=True,
        )
    ]
)
