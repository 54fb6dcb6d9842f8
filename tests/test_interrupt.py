"""Long solves can be followed and stopped: progress on stderr, SIGINT/SIGTERM answer with the best tour so far."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from arrange.datasets import author_csv, path
from arrange.problem import Item, Placeholder, Problem, load, load_author_all, save
from arrange.solver import HeuristicParams, HeuristicStats, Progress, SolveControl, SolveParams, as_tour, check, solve

STOP_WITHIN = 5.0  # seconds from the signal to the answer: "a second or two", with room for a busy machine


def uniform(n: int, seed: int, types: int = 1) -> Problem:
    """n items and n placeholders uniform in the unit square (`types` classes, dealt in turn), start = end = 0."""
    rng = np.random.default_rng(np.random.SeedSequence([n, seed]))
    xy = rng.uniform(0.0, 1.0, (2 * n, 2))
    names = [f"t{k}" for k in range(types)] if types > 1 else [""]
    items = [Item((float(x), float(y)), names[i % len(names)]) for i, (x, y) in enumerate(xy[:n])]
    places = [Placeholder((float(x), float(y)), names[i % len(names)]) for i, (x, y) in enumerate(xy[n:])]
    return Problem.create(items, places, (0.0, 0.0))


class Solve:
    """`arrange solve FILE --json ...` in a fresh process, with its stderr read line by line."""

    def __init__(self, path: Path, *extra: str, nice: int = 0) -> None:
        """`nice`: run the solve at that lower priority (os.nice), so that on a loaded machine the test's own
        reaction to a line comes before the solve's next step."""
        self.proc = subprocess.Popen([sys.executable, "-m", "arrange.cli", "solve", str(path), "--json", *extra],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     preexec_fn=(lambda: os.nice(nice)) if nice else None)
        self.err: list[str] = []
        self.sent = time.perf_counter()

    def wait_for(self, text: str) -> str:
        """The first stderr line holding `text` (the solve must still run then)."""
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self.err.append(line.rstrip("\n"))
            if text in line:
                assert self.proc.poll() is None
                return line
        raise AssertionError(f"the solve ended before printing {text!r}: {self.err}")

    def signal(self, sig: signal.Signals, after: float = 0.0) -> None:
        time.sleep(after)
        assert self.proc.poll() is None, "the solve ended before the signal: make the problem larger"
        self.proc.send_signal(sig)
        self.sent = time.perf_counter()

    def finish(self) -> tuple[int, str, str, float]:
        """Exit code, stdout, the whole stderr and the seconds from the last signal to the exit."""
        try:
            out, rest = self.proc.communicate(timeout=120)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.communicate()
        waited = time.perf_counter() - self.sent
        return self.proc.returncode, out, "\n".join(self.err + rest.splitlines()), waited


def assert_stopped_answer(path: Path, code: int, out: str, waited: float) -> None:
    """Exit 0 within STOP_WITHIN, status feasible, a tour the checker accepts, a finite bound and gap."""
    assert code == 0
    assert waited < STOP_WITHIN
    ans = json.loads(out)
    assert ans["status"] == "feasible"
    assert ans["message"] == "stopped on request"
    verdict = check(load(path), as_tour(ans["tour"]))
    assert verdict.feasible, verdict.errors
    assert ans["cost"] == pytest.approx(verdict.cost, rel=1e-9)
    assert ans["bound"] is not None and math.isfinite(ans["bound"]) and ans["bound"] <= ans["cost"]
    assert ans["gap"] is not None and 0 < ans["gap"] < 1


@pytest.fixture(scope="module")
def large(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A random 1,000-pair problem whose exact solve runs for minutes."""
    path = tmp_path_factory.mktemp("interrupt") / "uniform_1000.json"
    save(uniform(1000, 0), path)
    return path


def test_sigint_answers_with_the_best_tour_and_progress_is_logged(large: Path) -> None:
    """A progress line after about 2 s, then SIGINT: exit 0 within seconds with a checked feasible tour and a
    finite bound; the stderr log says the search was stopped."""
    run = Solve(large)
    header = run.wait_for("incumbent")
    first = run.wait_for(" s ")
    run.signal(signal.SIGINT)
    code, out, err, waited = run.finish()
    assert_stopped_answer(large, code, out, waited)
    assert header.split() == ["time", "incumbent", "bound", "gap", "stage"]
    # never before 2 s; then at the solver's next check, which a busy machine can delay by a second or more
    assert 2.0 <= float(first.split()[0]) < 2.0 + STOP_WITHIN
    assert "SIGINT: stopping the search" in err


def test_quiet_logs_no_progress(large: Path) -> None:
    """With --quiet the stderr holds no progress line, only the note about the stop."""
    run = Solve(large, "--quiet")
    run.signal(signal.SIGINT, after=3.0)
    code, out, err, waited = run.finish()
    assert code == 0 and json.loads(out)["status"] == "feasible"
    assert err.strip().splitlines() == [
        "arrange solve: SIGINT: stopping the search, answering with the best tour so far (once more to abort at once)"]


def test_sigint_stops_a_rearrangement_solve() -> None:
    """A 32-piece board reset (pick_cost 0.1 m, open for minutes): progress lines name the phase, then SIGINT
    ends it within seconds with the best plan so far, checked, and a finite bound."""
    board = path("rearrange", "chess", "immortal_1851_reset.json")
    run = Solve(board, "--time-limit", "120")
    line = run.wait_for(" s ")
    run.signal(signal.SIGINT)
    code, out, err, waited = run.finish()
    assert_stopped_answer(board, code, out, waited)
    assert "plans" in line or "local search" in line, line


def _lp_with_simplex_calls():  # type: ignore[no-untyped-def]
    """A random LP (300 columns, 200 rows) whose simplex calls its interrupt callback several times."""
    import highspy

    from arrange.solver.highs import new_highs

    h = new_highs()
    rng = np.random.default_rng(0)
    n = 300
    h.addCols(n, -rng.random(n), np.zeros(n), np.ones(n), 0, np.zeros(0, dtype=np.int32),
              np.zeros(0, dtype=np.int32), np.zeros(0))
    for _ in range(200):
        h.addRow(-highspy.kHighsInf, 5.0, 30, rng.choice(n, 30, replace=False).astype(np.int32), rng.random(30))
    return h


def test_an_exception_in_a_highs_callback_reaches_the_caller() -> None:
    """HiGHS swallows what a callback raises (its run returns an error status): through `subscribe` the
    exception interrupts the run and is raised by `run` once it is back; the instance solves on afterwards."""
    from arrange.solver.control import subscribe

    h = _lp_with_simplex_calls()
    calls: list[int] = []

    def handler(e: object) -> None:
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt

    off = subscribe([h.cbSimplexInterrupt], handler)
    with pytest.raises(KeyboardInterrupt):
        h.run()
    assert len(calls) == 2 and h.modelStatusToString(h.getModelStatus()) == "Interrupted by user"
    off()
    h.run()
    assert h.modelStatusToString(h.getModelStatus()) == "Optimal"


def test_a_second_sigint_landing_in_a_highs_callback_aborts() -> None:
    """Two SIGINTs whose handlers run inside a HiGHS callback: the first asks for the stop, the second's abort
    leaves the run (it was lost there, and the solve answered with exit 0 after saying 'aborted')."""
    from arrange.cli import Aborted, StopOnSignal
    from arrange.solver.control import subscribe

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers are set on the main thread only")
    h = _lp_with_simplex_calls()
    said: list[str] = []
    stops: list[int] = []

    def handler(e: object) -> None:
        if not stops:
            os.kill(os.getpid(), signal.SIGINT)  # its handler runs here, in the callback
            os.kill(os.getpid(), signal.SIGINT)

    off = subscribe([h.cbSimplexInterrupt], handler)
    with StopOnSignal(said.append, lambda: stops.append(1)), pytest.raises(Aborted):
        h.run()
    off()
    assert stops == [1] and said[-1] == "SIGINT again: aborted"


@pytest.mark.parametrize("which", ["links", "arcs", "rearrangement"])
def test_a_control_that_never_stops_changes_nothing(which: str) -> None:
    """Solving with a control (progress on every check, HiGHS callbacks on, no stop) gives the same answer as
    without one, on the link model (32 pairs), the arc model (a chess set-up) and a rearrangement (a board reset
    whose plans through a buffer are bounded apart)."""
    p = {"links": lambda: load_author_all(author_csv("32_ic"))[1003],
         "arcs": lambda: load(path("typed", "chess", "chess_08.json")),
         "rearrangement": lambda: load(path("rearrange", "chess", "legal_1750_reset.json"))}[which]()
    seen: list[Progress] = []
    with_control = solve(p, SolveParams(), SolveControl(on_progress=seen.append, after=0.0, every=1e-9))
    plain = solve(p, SolveParams())
    assert with_control.tour == plain.tour and with_control.status == plain.status == "optimal"
    assert seen and all(s.incumbent >= plain.cost - 1e-9 for s in seen)
    assert all(s.bound <= plain.cost + 1e-9 for s in seen)


@pytest.mark.slow
def test_sigterm_stops_a_typed_solve(tmp_path: Path) -> None:
    """SIGTERM during a typed (arc model) solve: the same answer with the best tour so far."""
    path = tmp_path / "typed_600.json"
    save(uniform(600, 1, types=3), path)
    run = Solve(path)
    run.wait_for("local search")
    run.signal(signal.SIGTERM)
    code, out, err, waited = run.finish()
    assert_stopped_answer(path, code, out, waited)
    assert "SIGTERM: stopping the search" in err


@pytest.mark.slow
def test_second_sigint_aborts_at_once(large: Path) -> None:
    """A second SIGINT while the first one's stop is under way (in the LP phase, where answering takes a moment)
    ends the process at once with exit 130 and no answer. The second is sent once the first is acknowledged:
    sent sooner, both may land while HiGHS holds the main thread and Python then runs its handler once (the
    first stop's answer takes about 0.3 s after the acknowledgement on an idle machine). On a loaded machine the
    second can still come after that answer (exit 0, no "again" on stderr): so the solve runs niced (under the
    slow tests' two workers three tries in a row once lost that race), it is tried again, at most five times,
    and the assertions hold for the last."""
    for _ in range(5):
        run = Solve(large, nice=10)
        run.wait_for(" LP, round")
        run.signal(signal.SIGINT)
        run.wait_for("once more to abort at once")
        run.signal(signal.SIGINT)
        code, out, err, waited = run.finish()
        if not (code == 0 and "SIGINT again" not in err):
            break
    assert code == 130
    assert out == ""
    assert "SIGINT again: aborted" in err
    assert waited < STOP_WITHIN


@pytest.mark.slow
def test_branch_and_cut_stops_on_request() -> None:
    """A stop requested from another thread during the branch and cut of a hard 300-pair instance: status feasible,
    the incumbent checked, the bound from the open nodes below it and above the LP bound's share."""
    p = load_author_all(author_csv("300"))[1085]
    control = SolveControl()
    timer = threading.Timer(6.0, control.request_stop)
    timer.start()
    try:
        sol = solve(p, SolveParams(), control)
    finally:
        timer.cancel()
    assert sol.status == "feasible" and sol.message == "stopped on request"
    assert check(p, sol.tour).feasible
    assert math.isfinite(sol.bound) and 0.99 * sol.cost < sol.bound < sol.cost


@pytest.mark.slow
def test_heuristic_method_stops_on_request() -> None:
    """The heuristic method stopped during its local search answers with its tour and the simple bound, its rounds
    cut short (how soon after the request is a matter of load: the command-line tests above time the stop)."""
    p = uniform(2000, 3)
    control = SolveControl()
    timer = threading.Timer(3.0, control.request_stop)
    timer.start()
    try:
        sol = solve(p, SolveParams(method="heuristic"), control)
    finally:
        timer.cancel()
    assert isinstance(sol.stats, HeuristicStats)
    assert sol.stats.search.rounds < HeuristicParams().round_count(p.n_items)
    assert sol.status == "feasible" and sol.message == "stopped on request"
    assert check(p, sol.tour).feasible
    assert math.isfinite(sol.bound) and sol.bound < sol.cost
