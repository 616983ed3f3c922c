"""The optional compiled part of the package: drake_vsadmit.model._kernels (C, against numpy's headers).

Optional: without a working C compiler the build says so and the package installs without it; it then runs on
the numpy references, with the same results (drake_vsadmit.model.kernels).  Everything else is declared in
pyproject.toml.
"""

import numpy
from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "drake_vsadmit.model._kernels",
            ["drake_vsadmit/model/_kernels.c"],
            include_dirs=[numpy.get_include()],
            # No fused multiply-adds or other reassociation: the kernels must round as the numpy references do.
            extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"],
            optional=True,
        )
    ]
)
