"""Builds the C core (core/src, unchanged) and its numpy binding (src/starsieve/_core*.c, one part a core
file) into the extension starsieve._core."""

import numpy
from setuptools import Extension, setup

BINDING = ["_core.c", "_core_mesh.c", "_core_index.c", "_core_cellcap.c", "_core_exact.c", "_core_roll.c",
           "_core_image.c", "_core_identify.c", "_core_pixels.c"]
CORE = ["ss_mesh.c", "ss_cap.c", "ss_index.c", "ss_cellcap.c", "ss_exact.c", "ss_lis.c", "ss_patterns.c", "ss_track.c", "ss_attitude.c",
        "ss_roll.c", "ss_image.c", "ss_sort.c", "ss_status.c", "ss_camera.c", "ss_match.c", "ss_find.c", "ss_refit.c", "ss_solve.c", "ss_uncertainty.c", "ss_flight.c"]

setup(
    ext_modules=[
        Extension(
            "starsieve._core",
            sources=[f"src/starsieve/{f}" for f in BINDING] + [f"core/src/{f}" for f in CORE],
            include_dirs=["core/include", "src/starsieve", numpy.get_include()],
            depends=["src/starsieve/_core.h", "core/include/starsieve.h", "core/src/ss_crc_table.h"],
            extra_compile_args=["-std=c99", "-O3"],
        )
    ]
)
