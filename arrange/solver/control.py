"""A running solve's link to its caller: a stop request that every long loop checks, and progress reports.

The caller (the command line, a notebook, another thread) holds a `SolveControl`, passes it to `solve`, and may
call `request_stop()` at any time, for example from a signal handler: the solver then ends its search at the
next check (between local-search chunks, LP rounds, branch-and-cut nodes, or inside a HiGHS run through its
interrupt callbacks) and answers with the best tour found, status `feasible`, with a valid bound. The library
never installs signal handlers itself. Progress goes to `on_progress` as `Progress` values, the first once
the solve has run `after` seconds, then at most one every `every` seconds; the reports never change what
the solver does, only what the caller sees.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

STOPPED = "stopped on request"


@dataclass(frozen=True)
class Progress:
    """One progress report: seconds since the solve began, the best tour's cost (inf: none yet), the best
    lower bound (-inf: none yet), and what the solver is doing."""

    seconds: float
    incumbent: float
    bound: float
    stage: str

    @property
    def gap(self) -> float:
        """(incumbent - bound) / incumbent; inf while either is missing."""
        if not (math.isfinite(self.incumbent) and math.isfinite(self.bound)):
            return math.inf
        return max(0.0, (self.incumbent - self.bound) / max(abs(self.incumbent), 1e-12))


class SolveControl:
    """Stop request and progress reports of one solve (see the module docstring)."""

    def __init__(self, on_progress: Callable[[Progress], None] | None = None, after: float = 2.0,
                 every: float = 3.0, stop_when: Callable[[], bool] | None = None) -> None:
        """`stop_when()`, if given, is asked at every check too (a caller's own stop flag)."""
        if not (after >= 0 and every > 0):
            raise ValueError(f"after, every: expected after >= 0 and every > 0, got {after!r}, {every!r}")
        self.on_progress = on_progress
        self.after, self.every = float(after), float(every)
        self._stop = False
        self._stop_when = stop_when
        self._t0 = time.perf_counter()
        self._next = self._t0 + self.after
        self.incumbent = math.inf
        self.bound = -math.inf
        self.stage = ""

    # --- stop ----------------------------------------------------------------
    def request_stop(self) -> None:
        """Ask the solve to end its search and answer with what it has (safe from a signal handler)."""
        self._stop = True

    @property
    def stop_requested(self) -> bool:
        return self._stop or (self._stop_when is not None and bool(self._stop_when()))

    # --- progress ------------------------------------------------------------
    def start(self) -> None:
        """Start the clock of the reports (`solve` calls this when it begins)."""
        self._t0 = time.perf_counter()
        self._next = self._t0 + self.after
        self.incumbent, self.bound, self.stage = math.inf, -math.inf, ""

    def due(self) -> bool:
        """True when a report would be passed on now (so a loop computes its bound only then)."""
        return self.on_progress is not None and time.perf_counter() >= self._next

    def update(self, stage: str, incumbent: float | None = None, bound: float | None = None) -> None:
        """Record the solver's state (the best values seen are kept) and pass a report on when one is due."""
        self.stage = stage
        if incumbent is not None and incumbent < self.incumbent:
            self.incumbent = float(incumbent)
        if bound is not None and bound > self.bound:
            self.bound = float(bound)
        now = time.perf_counter()
        if self.on_progress is not None and now >= self._next:
            self._next = now + self.every
            self.on_progress(Progress(now - self._t0, self.incumbent, min(self.bound, self.incumbent), stage))

    # --- HiGHS -----------------------------------------------------------------
    def watch(self, h: Any, stage: str, mip: bool) -> Callable[[], None]:
        """Subscribe to `h`'s interrupt callbacks (MIP, or simplex and interior point for LPs): each call stops the
        run when a stop was requested and passes on the MIP's dual bound (a bound for the whole problem, as the
        model is a relaxation; its primal solutions may hold subtours, so they are not reported as tours).
        Returns the function that unsubscribes."""

        def on_interrupt(e: Any) -> None:
            # the flag is set on every call, as HiGHS keeps the last value
            e.interrupt(self.stop_requested)
            if mip and self.due():
                dual = float(e.data_out.mip_dual_bound)
                self.update(stage, bound=dual if math.isfinite(dual) else None)

        return subscribe([h.cbMipInterrupt] if mip else [h.cbSimplexInterrupt, h.cbIpmInterrupt], on_interrupt)


def subscribe(events: list[Any], handler: Callable[[Any], None]) -> Callable[[], None]:
    """Subscribe `handler` to each of a HiGHS instance's callback `events`; returns the function that
    unsubscribes it again. HiGHS swallows what a callback raises (its run just returns an error status), so an
    exception in `handler` (a KeyboardInterrupt, or the abort of a second SIGINT landing there) interrupts the
    run and is kept on the instance, for `highs.Highs.run` to raise once the run is back."""
    guarded = []
    for ev in events:
        owner = ev.highs

        def guard(e: Any, owner: Any = owner) -> None:
            if getattr(owner, "callback_error", None) is not None:
                e.interrupt(True)
                return
            try:
                handler(e)
            except BaseException as exc:
                owner.callback_error = exc
                e.interrupt(True)

        ev.subscribe(guard)
        guarded.append((ev, guard))

    def unsubscribe() -> None:
        for ev, guard in guarded:
            ev.unsubscribe(guard)

    return unsubscribe


def stopped(control: SolveControl | None) -> bool:
    """True when `control` exists and a stop was requested."""
    return control is not None and control.stop_requested
