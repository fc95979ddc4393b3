"""The one thing pyproject.toml cannot yet say in a stable way: the compiled reduction walk.

quatconv/core/_walk.c is the inner loop of keyframe reduction (about 10x faster than the same walk in numpy),
built against the Python C API with no numpy headers. -ffp-contract=off: no fused multiply-adds, so
the kept keys do not depend on which instructions the compiler chose.
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension("quatconv.core._walk", sources=["quatconv/core/_walk.c"], extra_compile_args=["-ffp-contract=off"])
    ]
)
