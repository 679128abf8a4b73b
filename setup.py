"""Builds the C core (core/src, unchanged) into the extension starsieve._core."""

import numpy
from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "starsieve._core",
            sources=["src/starsieve/_core.c", "core/src/ss_mesh.c", "core/src/ss_cap.c", "core/src/ss_index.c",
                     "core/src/ss_cellcap.c", "core/src/ss_exact.c", "core/src/ss_lis.c", "core/src/ss_track.c", "core/src/ss_attitude.c", "core/src/ss_roll.c",
                     "core/src/ss_image.c", "core/src/ss_sort.c", "core/src/ss_status.c"],
            include_dirs=["core/include", numpy.get_include()],
            extra_compile_args=["-std=c99", "-O3"],
        )
    ]
)
