"""The `arrange` command line: `arrange solve FILE` and the demos `arrange chess | pack | conveyor`.

Exit codes of `solve`: 0 a tour was found, 1 no tour (infeasible or the solver failed), 2 bad input.
Exit codes of the demos: 0 the final state is the target (perception and ground truth agree), 1 it is
not (the report says why), 2 bad input (nothing is written).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    from arrange.problem import Problem
    from arrange.runs import DemoConfig
    from arrange.solver import Progress

EXIT_OK, EXIT_NO_TOUR, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse with exit code 2 and the message on stderr (its default too, stated here on purpose)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


T = TypeVar("T")


def _checked(convert: Callable[[str], T], ok: Callable[[T], bool], what: str) -> Callable[[str], T]:
    """An argparse type: `convert` the text, then refuse it unless `ok`, naming what was expected."""

    def parse(text: str) -> T:
        try:
            v = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not ok(v):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return v

    return parse


_positive_float = _checked(float, lambda v: 0 < v < float("inf"), "a positive number of seconds")
_nonneg_int = _checked(int, lambda v: v >= 0, "a non-negative integer")
_positive_int = _checked(int, lambda v: v >= 1, "a positive integer")
_gap = _checked(float, lambda v: 0 <= v < 1, "a relative gap 0 <= gap < 1 (e.g. 0.001)")


def build_parser() -> argparse.ArgumentParser:
    from arrange.solver.params import DEMO_METHODS, DEMO_NODE_LIMIT, DEMO_TIME_LIMIT, METHODS

    parser = _Parser(prog="arrange", description="Tabletop-arm arrangement with an exact assignment-routing solver.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("solve", help="solve an arrange-problem/1 file (or one experiment of the study's CSV)")
    s.add_argument("file",
                   help="problem file: .json (arrange-problem/1) or the study's .csv / .csv.gz (with --experiment)")
    s.add_argument("--method", choices=METHODS, default="mip", help="solver (default: mip, exact with HiGHS)")
    s.add_argument("--solver", default="CBC", help="with --method pulp: the PuLP solver (CBC, HiGHS, GUROBI, ...)")
    s.add_argument("--time-limit", type=_positive_float, default=None, metavar="S", help="stop after S seconds")
    s.add_argument("--node-limit", type=_positive_int, default=None, metavar="N",
                   help="with --method mip: stop the search after N branch-and-bound nodes (on a rearrangement, "
                        "each of its two phases; a limit of work: the same answer on every run, unless the time "
                        "limit comes first)")
    s.add_argument("--gap", type=_gap, default=0.0, help="relative gap at which to stop (default 0: prove optimality)")
    s.add_argument("--seed", type=_nonneg_int, default=0, help="random seed of the solver (default 0)")
    s.add_argument("--threads", type=int, default=1, help="solver threads (default 1)")
    s.add_argument("--experiment", type=int, default=None, help="for .csv files: the Experiment number, e.g. 1003")
    s.add_argument("--max-orders", type=int, default=2_000_000, help="shaking: refuse more item orders than this")
    s.add_argument("--prune", action="store_true", help="shaking: skip orders by a lower bound")
    s.add_argument("--json", action="store_true", help="print the answer as JSON")
    s.add_argument("--quiet", action="store_true",
                   help="no progress log on stderr (by default a line every few seconds once a solve runs 2 s)")
    for name, what in (("chess", "set up a chess position (the standard start by default) from a random scatter"),
                       ("pack", "pack scattered objects of several classes into a typed tray"),
                       ("conveyor", "pack objects that arrive on a belt in groups, group by group")):
        d = sub.add_parser(name, help=what, description=what)
        d.add_argument("--seed", type=_nonneg_int, default=0, help="the one seed of the run (default 0)")
        if name == "chess":
            d.add_argument("--target", default=None, metavar="FEN",
                           help="target placement (FEN or its first field, or 'start'; default: the standard "
                                "start; with --from also 'empty': every piece into storage)")
            d.add_argument("--from", dest="from_position", default=None, metavar="FEN|FILE.pgn",
                           help="start from this placement (a FEN, 'start', 'empty', or the final position of a "
                                "PGN file's first game): its pieces stand on their squares, the rest of the set "
                                "in storage")
            d.add_argument("--scatter-all", action="store_true",
                           help="scatter the whole 32-piece set even when the target needs fewer")
        else:
            d.add_argument("--classes", type=_nonneg_int, default=4, metavar="K", help="object classes (default 4)")
            d.add_argument("--objects", type=_nonneg_int, default=12, metavar="N", help="objects (default 12)")
        if name == "pack":
            d.add_argument("--resort", type=_nonneg_int, default=0, metavar="K",
                           help="K objects start in compartments of another class (a staging cell is added)")
        if name == "conveyor":
            d.add_argument("--groups", type=_nonneg_int, default=3, metavar="G", help="belt stops (default 3)")
        d.add_argument("--out", default=None, metavar="DIR", help=f"run folder (default ./out/{name}-SEED)")
        d.add_argument("--frames", type=_nonneg_int, default=0, metavar="K",
                       help="save a PNG frame every K simulation steps (default 0: none)")
        d.add_argument("--video", action="store_true", help="write run.mp4 (frames every K steps, or every 48)")
        d.add_argument("--method", choices=DEMO_METHODS, default="mip",
                       help="tour solver (default mip: exact)")
        d.add_argument("--time-limit", type=_positive_float, default=DEMO_TIME_LIMIT, metavar="S",
                       help=f"solver time limit per solve (default {DEMO_TIME_LIMIT:g} s): a cap; the node limit "
                            "should end the search first")
        d.add_argument("--node-limit", type=_positive_int, default=DEMO_NODE_LIMIT, metavar="N",
                       help=f"with --method mip: branch-and-bound nodes per solve phase (default {DEMO_NODE_LIMIT}); "
                            "a limit of work, so that the seed decides the plan, not the machine's speed")
        d.add_argument("--repair-rounds", type=_nonneg_int, default=2, metavar="R",
                       help="closed loop: extra rounds when the final reading is wrong (default 2)")
        d.add_argument("--noise", action="store_true", help="camera noise on (depth, pose, lighting)")
        d.add_argument("--faults", default="", metavar="SPEC",
                       help="inject faults: kind[:count],... of knock, slip, steal, intrude, blind (moments drawn "
                            "from --seed)")
        d.add_argument("--quiet", action="store_true", help="no progress output, only the summary")
    from arrange.batch.cli import add_batch_parser

    add_batch_parser(sub)
    return parser


def _read_problem(args: argparse.Namespace) -> Problem:
    from arrange.problem import ProblemError, load, load_author_csv

    path = Path(args.file)
    if path.name.lower().endswith((".csv", ".csv.gz")):
        if args.experiment is None:
            raise ProblemError(f"{path}: a CSV of the study holds many experiments; choose one with --experiment N")
        return load_author_csv(path, args.experiment)
    if args.experiment is not None:
        raise ProblemError(f"{path}: --experiment applies to the study's .csv (.csv.gz) files only")
    return load(path)


def _table(problem: Problem, sol_dict: dict[str, object]) -> str:
    lines = []
    name = problem.name or "problem"
    last = f"pick_cost {problem.pick_cost:g} per move" if problem.is_rearrangement else \
        f"{len(problem.sections)} section(s)"
    lines.append(f"{name}: {problem.n_items} items, {problem.n_placeholders} placeholders, "
                 f"{len(problem.types)} type(s), {last}")
    tour = sol_dict["tour"]
    assert isinstance(tour, list)
    if problem.is_rearrangement and sol_dict["status"] in ("optimal", "feasible"):
        lines.extend(_rearrangement_rows(problem, tour) if tour else ["0 moves: every item stays where it stands"])
    elif tour:
        lines.append(f"{'step':>4}  {'item':>5}  {'placeholder':>11}  {'type':<16} {'section':>7}")
        for k, (i, p) in enumerate(tour, start=1):
            it = problem.items[i]
            lines.append(f"{k:>4}  {i:>5}  {p:>11}  {it.type or '-':<16} {it.section:>7}")
    cost, bound, gap = sol_dict["cost"], sol_dict["bound"], sol_dict["gap"]
    lines.append(f"status {sol_dict['status']}   cost {cost}   bound {bound}   gap {gap}   "
                 f"{sol_dict['seconds']} s   method {sol_dict['method']}")
    if sol_dict.get("message"):
        lines.append(f"note: {sol_dict['message']}")
    return "\n".join(lines)


def _rearrangement_rows(problem: Problem, tour: list[list[int]]) -> list[str]:
    """One row per move with where the item stood before it ("free": still where it lay) and whether it moves
    again later (the placeholder held it in passing), then the count of moves, passes and items left standing."""
    where: list[int | None] = [it.at for it in problem.items]
    last = {i: k for k, (i, _) in enumerate(tour)}
    rows = [f"{'step':>4}  {'item':>5}  {'type':<16} {'from':>6}  {'to':>6}"]
    for k, (i, p) in enumerate(tour):
        here = where[i]
        note = "  in passing" if last[i] > k else ""
        rows.append(f"{k + 1:>4}  {i:>5}  {problem.items[i].type or '-':<16} "
                    f"{'free' if here is None else here:>6}  {p:>6}{note}")
        where[i] = p
    passes = len(tour) - len(last)
    rows.append(f"{len(tour)} moves ({passes} in passing), {problem.n_items - len(last)} of {problem.n_items} "
                f"items not moved")
    return rows


def _progress_printer() -> Callable[[Progress], None]:
    """Progress lines on stderr the way MIP solvers log: time, incumbent, bound, gap, what runs now."""
    header = [False]

    def num(x: float) -> str:
        return f"{x:12.6f}" if math.isfinite(x) else f"{'-':>12}"

    def show(p: Progress) -> None:
        if not header[0]:
            header[0] = True
            sys.stderr.write(f"{'time':>8}  {'incumbent':>12}  {'bound':>12}  {'gap':>8}  stage\n")
        gap = f"{100 * p.gap:7.3f}%" if math.isfinite(p.gap) else f"{'-':>8}"
        sys.stderr.write(f"{p.seconds:6.1f} s  {num(p.incumbent)}  {num(p.bound)}  {gap}  {p.stage}\n")
        sys.stderr.flush()

    return show


def cmd_solve(args: argparse.Namespace) -> int:
    from arrange.problem import ProblemError
    from arrange.solver import PulpParams, ShakingParams, SolveControl, SolveParams, SolverError, solve

    try:
        problem = _read_problem(args)
        params = SolveParams(method=args.method, time_limit=args.time_limit, rel_gap=args.gap, seed=args.seed,
                             threads=args.threads, node_limit=args.node_limit,
                             shaking=ShakingParams(args.max_orders, args.prune),
                             pulp=PulpParams(args.solver))
    except (ProblemError, ValueError) as e:
        print(f"arrange solve: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    control = SolveControl(on_progress=None if args.quiet else _progress_printer())

    def say(text: str) -> None:
        sys.stderr.write(f"arrange solve: {text}\n")
        sys.stderr.flush()

    with StopOnSignal(say, control.request_stop, "stopping the search, answering with the best tour so far"):
        try:
            sol = solve(problem, params, control)
        except SolverError as e:
            print(f"arrange solve: {e}", file=sys.stderr)
            return EXIT_BAD_INPUT
        d = sol.to_dict()
        print(json.dumps(d) if args.json else _table(problem, d), flush=True)
    return EXIT_OK if sol.status in ("optimal", "feasible") else EXIT_NO_TOUR


def _demo_config(args: argparse.Namespace) -> DemoConfig:
    from arrange.runs import DemoConfig

    kw: dict[str, object] = {"demo": args.command, "seed": args.seed, "method": args.method,
                             "time_limit": args.time_limit, "node_limit": args.node_limit,
                             "repair_rounds": args.repair_rounds,
                             "noise": args.noise, "frames": args.frames, "faults": args.faults}
    if args.command == "chess":
        if args.from_position is not None:
            kw["from_position"] = _position(args.from_position)
        if args.target is not None:
            from arrange.scenes.chess import parse_target

            parse_target(args.target, "--target", allow_empty=args.from_position is not None)  # names the flag
            kw["target"] = args.target
        kw["scatter_all"] = args.scatter_all
    else:
        kw["n_classes"], kw["n_objects"] = args.classes, args.objects
    if args.command == "pack":
        kw["resort"] = args.resort
    if args.command == "conveyor":
        kw["n_groups"] = args.groups
    return DemoConfig(**kw)  # type: ignore[arg-type]


# scene configuration fields that come straight from a demo's flags
_FLAGS = {"n_objects": "objects", "n_classes": "classes", "resort": "resort", "n_sections": "groups"}


def _as_flags(message: str, args: argparse.Namespace) -> str:
    """A scene configuration's error in the terms of the command line: `packing.Config.resort: ...` becomes
    `--resort 13: ... (packing.Config.resort)` when that field came from a flag."""
    head, sep, rest = message.partition(": ")
    scene, _, name = head.rpartition(".")
    flag = _FLAGS.get(name)
    if not sep or not scene.endswith(".Config") or flag is None or not hasattr(args, flag):
        return message
    return f"--{flag} {getattr(args, flag)}: {rest} ({head})"


def _position(text: str) -> str:
    """A start placement from `--from`: a PGN file's final position (named by its path), else the text as a FEN;
    ValueError naming the file and the move, or the FEN."""
    from arrange.scenes.chess import parse_target, placement_of, position_of_pgn

    path = Path(text)
    if path.suffix.lower() == ".pgn" or path.is_file():
        try:
            raw = path.read_text(encoding="utf-8", errors="replace")
        except OSError as e:
            raise ValueError(f"--from {text}: cannot read: {e.strerror or e}") from None
        placement = position_of_pgn(raw, f"--from {text}")
        parse_target(placement, f"--from {text} (its final position)")
        return placement
    return placement_of(parse_target(text, "--from", allow_empty=True))


def _writable_folder(path: Path) -> None:
    """Create `path` if needed and check a file can be written there; OSError naming the folder if not."""
    import tempfile  # loaded by the demos only

    if path.exists() and not path.is_dir():
        raise OSError(f"output folder {path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise OSError(f"output folder {path}: cannot write there ({e.strerror or e})") from None


class _Progress:
    """Progress of a demo on stderr: a bar redrawn in place on a terminal; in a log (stderr not a terminal) a few
    plain lines: stage changes, every tenth move, the last one and every move that did not end placed."""

    def __init__(self, quiet: bool, width: int = 30, tty: bool | None = None) -> None:
        self.quiet, self.width = quiet, width
        self.tty = sys.stderr.isatty() if tty is None else tty
        self.open = False
        self.failed = 0

    def stage(self, text: str) -> None:
        if not self.quiet:
            self._end()
            sys.stderr.write(f"  {text}\n")
            sys.stderr.flush()

    def move(self, done: int, total: int, rec: object) -> None:
        outcome = getattr(rec, "outcome", "placed")
        if outcome != "placed":
            self.failed += 1
        if self.quiet:
            return
        miss = f", {self.failed} not placed" if self.failed else ""
        if not self.tty:
            if outcome != "placed":
                sys.stderr.write(f"  move {done}: {getattr(rec, 'type', '')} -> {getattr(rec, 'slot', '')} "
                                 f"{outcome}\n")
            if done % 10 == 0 or done == total:
                sys.stderr.write(f"  moves {done}/{total}{miss}\n")
            sys.stderr.flush()
            return
        filled = round(self.width * done / max(total, 1))
        bar = "#" * filled + "-" * (self.width - filled)
        sys.stderr.write(f"\r  moves [{bar}] {done}/{total}{miss}")
        sys.stderr.flush()
        self.open = True

    def _end(self) -> None:
        if self.open:
            sys.stderr.write("\n")
            self.open = False

    def close(self) -> None:
        if not self.quiet:
            self._end()


class Aborted(Exception):
    """A second SIGINT or SIGTERM: stop at once (exit 128 + the signal's number, 130 for SIGINT)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopOnSignal:
    """While active, the first SIGINT or SIGTERM asks the work to stop (`reason()` names the signal, `on_stop` is
    called) and says so; a second one aborts at once (`Aborted`). The previous handlers come back on exit; off the
    main thread (where handlers cannot be set) it does nothing."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, say: Callable[[str], None] | None = None, on_stop: Callable[[], None] | None = None,
                 what: str = "stopping after the current step") -> None:
        self._why = ""
        self._say, self._on_stop, self._what = say, on_stop, what
        self._saved: dict[int, object] = {}

    def reason(self) -> str:
        return self._why

    def _handle(self, signum: int, _frame: object) -> None:
        if self._why:
            if self._say is not None:
                self._say(f"{signal.Signals(signum).name} again: aborted")
            raise Aborted(signum)
        self._why = signal.Signals(signum).name
        if self._on_stop is not None:
            self._on_stop()
        if self._say is not None:
            self._say(f"{self._why}: {self._what} (once more to abort at once)")

    def __enter__(self) -> StopOnSignal:
        if threading.current_thread() is threading.main_thread():
            for s in self.SIGNALS:
                self._saved[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, h in self._saved.items():
            signal.signal(s, h)  # type: ignore[arg-type]


def _state_word(ok: bool) -> str:
    return "correct" if ok else "NOT correct"


def summary(result: object, folder: Path, wall: float) -> str:
    """The one-screen summary of a demo run."""
    from arrange.record import combined, stop_reason
    from arrange.runs import LAID_DOWN, STOOD_UP, DemoResult, buffer_moves, nothing_to_move
    from arrange.scenes import task_of

    assert isinstance(result, DemoResult)
    c = result.config
    ct = combined(result)
    lines = [f"arrange {c.demo} demo, seed {c.seed} -> {folder}/"]
    need = task_of(result.spec).needed_moves()
    moves = "1 move" if need == 1 else f"{need} moves"
    lines.append(f"  pieces found     {result.pieces_found} (the target needs {moves} or more)")
    if ct is not None:
        rel = 100.0 * (ct.cost - ct.greedy_cost) / ct.greedy_cost if ct.greedy_cost > 0 else 0.0
        why = stop_reason(result)
        lines.append(f"  tour length      {ct.cost:.3f} m ({c.method}, {ct.status}); greedy {ct.greedy_cost:.3f} m "
                     f"({rel:+.1f} %)")
        if why:
            lines.append(f"  not proven       {why}")
        lines.append(f"  solve time       {result.timings.get('solve', 0.0):.1f} s")
    placed = sum(m.outcome == "placed" for m in result.moves)
    stood = sum(m.outcome == STOOD_UP for m in result.moves)
    laid = sum(m.outcome == LAID_DOWN for m in result.moves)
    repairs = len([r for r in result.rounds if r.round > 0])
    via = buffer_moves(result)
    lines.append(f"  moves succeeded  {placed} / {len(result.moves) - stood - laid} ({repairs} repair round(s)"
                 + (f", {via} through a buffer" if via else "")
                 + (f", {laid} piece(s) on its head laid down" if laid else "")
                 + (f", {stood} lying object(s) stood up)" if stood else ")"))
    v = result.verdict
    if v is not None:
        lines.append(f"  final state      {_state_word(v.correct)} (perception: {_state_word(v.perceived.correct)}, "
                     f"ground truth: {_state_word(v.ground_truth.correct)})")
        for p in list(v.perceived.problems)[:5]:
            lines.append(f"                   - {p}")
    if nothing_to_move(result):
        lines.append("  nothing to move  the first reading found every object where the target wants it")
    elif result.error:
        lines.append(f"  stopped early    {result.error}")
    t = result.timings
    split = ", ".join(f"{k} {t[k]:.1f}" for k in ("render", "perceive", "solve", "execute", "frames") if k in t)
    lines.append(f"  wall time        {wall:.1f} s ({split})")
    lines.append(f"  report           {folder / 'report.md'}")
    return "\n".join(lines)


def cmd_demo(args: argparse.Namespace) -> int:
    """Run one demo: validate everything first (exit 2, nothing written), then run and record."""
    from arrange.pipeline import prepare, run_demo
    from arrange.record import VIDEO_EVERY, FrameSink, write_run

    prog = f"arrange {args.command}"
    try:
        config = _demo_config(args)
        prepare(config)  # a scene that cannot be sampled is bad input too
    except ValueError as e:
        print(f"{prog}: {_as_flags(str(e), args)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    folder = Path(args.out) if args.out else Path("out") / f"{args.command}-{args.seed}"
    try:
        _writable_folder(folder)
    except OSError as e:
        print(f"{prog}: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    progress = _Progress(args.quiet)
    sink = None
    if args.frames or args.video:
        sink = FrameSink(folder, args.frames or VIDEO_EVERY, pngs=args.frames > 0, video=args.video)
    t0 = time.perf_counter()
    stop = StopOnSignal(progress.stage)
    try:
        with stop:
            result = run_demo(config, on_move=progress.move, frame_sink=sink, on_stage=progress.stage,
                              stop=stop.reason)
    finally:
        progress.close()
        if sink is not None:
            sink.close()
    write_run(result, folder, ["arrange", *getattr(args, "argv", [])])
    print(summary(result, folder, time.perf_counter() - t0))
    return EXIT_OK if result.correct else EXIT_NO_TOUR


def cmd_batch(args: argparse.Namespace) -> int:
    from arrange.batch.cli import cmd_batch as run

    return run(args)


COMMANDS = {"solve": cmd_solve, "chess": cmd_demo, "pack": cmd_demo, "conveyor": cmd_demo, "batch": cmd_batch}


def _innermost(parser: argparse.ArgumentParser, argv: Sequence[str]) -> argparse.ArgumentParser:
    """The (sub)command parser that the words of `argv` lead to: `arrange batch pack ...` -> batch pack's."""
    for word in argv:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if subs and word in subs[0].choices:
            parser = subs[0].choices[word]
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # named by the command they were given to, with its usage (argparse names the top level)
        _innermost(parser, argv).error(f"unrecognized arguments: {' '.join(extra)}")
    args.argv = argv
    try:
        return COMMANDS[args.command](args)
    except Aborted as e:
        print(f"arrange {args.command}: aborted", file=sys.stderr)
        return 128 + e.signum
    except BrokenPipeError:  # the reader of stdout left (`arrange solve FILE --json | head -c 100`)
        # no traceback; stdout goes to /dev/null so that the interpreter's last flush at exit fails no more
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


if __name__ == "__main__":
    raise SystemExit(main())
