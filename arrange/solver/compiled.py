"""Whether the solver's kernels run compiled, and one warning when they run as plain Python or are stale.

The kernel modules (`localsearch`, `flows`, `linalg`, `movegains`) are compiled with Cython at install; a
compiled module shadows its .py source. Without a compiler the source runs as plain Python (same results, much
slower); a compiled module older than its source would run the old logic, so both get a one-line warning on the
`arrange.solver` logger (shown on stderr when logging is not configured).
"""

from __future__ import annotations

import logging
from pathlib import Path

KERNELS = ("localsearch", "flows", "linalg", "movegains")
STALE_SLACK_S = 5.0
_warned: set[str] = set()


def note(module: str, file: str, compiled: bool) -> None:
    """Called by each kernel module at import: warn once per process if it is plain Python or stale."""
    log = logging.getLogger("arrange.solver")
    if not compiled:
        if "plain" not in _warned:
            _warned.add("plain")
            log.warning("arrange: the solver kernels are not compiled (no C compiler at install?); running them "
                        "as plain Python, much slower")
        return
    built = Path(file)
    source = built.with_name(module.rsplit(".", 1)[-1] + ".py")
    try:
        # a few seconds' slack: an install may write the source just after the compiled module
        stale = source.stat().st_mtime > built.stat().st_mtime + STALE_SLACK_S
    except OSError:
        return
    if stale and module not in _warned:
        _warned.add(module)
        log.warning(f"arrange: the compiled {module} is older than {source.name}; rebuild it with "
                    "`pip install -e .` (or `make`)")


def kernels_compiled() -> bool:
    """True when every kernel module runs compiled (imports them, and so numpy)."""
    import importlib

    return all(not str(importlib.import_module(f"arrange.solver.{name}").__file__).endswith(".py")
               for name in KERNELS)
