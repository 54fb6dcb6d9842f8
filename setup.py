"""Build hook: compile the solver's kernels (plain-Python sources with Cython .pxd types) ahead of time.

Every extension is optional: without a C compiler the package still installs and the same modules run as
plain Python (much slower), with a one-line warning at run time. Floating point stays IEEE: no fast-math and
no fused multiply-add, so the compiled kernels give the plain-Python kernels' results bit for bit.
"""

from __future__ import annotations

import sys

from setuptools import Extension, setup

KERNELS = ("localsearch", "flows", "linalg", "movegains")
DIRECTIVES = {
    "language_level": 3,
    "boundscheck": False,
    "wraparound": True,  # negative indices keep their Python meaning
    "cdivision": False,  # % and // keep their Python meaning on negative operands
    "initializedcheck": False,
    "infer_types": True,
    "annotation_typing": False,  # the .pxd files give the C types; the annotations are for readers and mypy
    "embedsignature": True,
}
CFLAGS = ["-fno-fast-math", "-ffp-contract=off"] if sys.platform != "win32" else ["/fp:precise"]


def extensions() -> list[Extension]:
    try:
        from Cython.Build import cythonize
    except ImportError:  # only when built without the build requirements (e.g. --no-build-isolation)
        sys.stderr.write("arrange: Cython is not installed; the solver kernels will run as plain Python\n")
        return []
    mods = [Extension(f"arrange.solver.{k}", [f"arrange/solver/{k}.py"], extra_compile_args=CFLAGS) for k in KERNELS]
    out = cythonize(mods, compiler_directives=DIRECTIVES, quiet=True)
    for ext in out:
        ext.optional = True  # set after cythonize, which does not carry it over
    return out


setup(ext_modules=extensions())
