"""`arrange batch solve PATH... --out RESULTS.jsonl` and `arrange batch chess|pack|conveyor --seeds R --out DIR`.

The options of `arrange solve` and of each demo are taken from their own parsers, so a batch accepts
exactly what a single run does. Exit codes: 0 every line of the results file is a success, 1 some line
is an error, 2 bad arguments (nothing written), 128 + the signal when SIGINT or SIGTERM stopped it.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from arrange.batch.ranges import parse_range

if TYPE_CHECKING:
    from arrange.batch.engine import Engine

EXIT_BAD_INPUT = 2
DEMO_COMMANDS = ("chess", "pack", "conveyor")
DEMO_KILL_AFTER = 600.0  # s: a demo run takes 10-30 s; one still going after this is stuck
# A demo worker's memory creeps up by a few MB a run (PyBullet, plots): a fresh process every this many runs
DEMO_RUNS_PER_WORKER = 50


def _range_arg(text: str) -> tuple[int, ...]:
    try:
        return parse_range(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _int_at_least(low: int, what: str) -> Any:
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return v
    return parse


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}") from None
    if not 0 < v < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return v


def _borrow(parser: argparse.ArgumentParser, source: argparse.ArgumentParser, skip: set[str],
            title: str) -> list[argparse.Action]:
    """Give `parser` the options of `source` (a single run's parser) except `skip`; returns those taken.

    argparse has no public list of a parser's options, so this reads `_actions`, as `parents=` does.
    """
    group = parser.add_argument_group(title)
    taken = []
    for action in source._actions:
        if action.dest in skip or not action.option_strings:
            continue
        group._add_action(action)
        taken.append(action)
    return taken


def _engine_options(p: argparse.ArgumentParser, kill_default: str) -> None:
    g = p.add_argument_group("how the batch runs")
    g.add_argument("--workers", type=_int_at_least(1, "a positive number of workers"), default=None, metavar="N",
                   help="runs at once (default: this machine's cores; with Ray: the cluster's CPUs)")
    g.add_argument("--engine", choices=("local", "ray"), default="local",
                   help="local: a pool of worker processes (default); ray: Ray tasks, one CPU each")
    g.add_argument("--address", default=None, metavar="ADDR",
                   help="with --engine ray: join the Ray cluster at ADDR (default: start a local Ray for the run)")
    g.add_argument("--retries", type=_int_at_least(0, "a non-negative number of retries"), default=1, metavar="R",
                   help="further tries of a run that raised, whose worker died or that ran too long (default 1)")
    g.add_argument("--retry-errors", action="store_true",
                   help="run again the problems whose line is an error, and replace their lines")
    g.add_argument("--kill-after", type=_seconds, default=None, metavar="S",
                   help=f"stop a run still going after S seconds and record it as an error (default: {kill_default})")
    g.add_argument("--quiet", action="store_true", help="no progress on stderr, only the summary")


def add_batch_parser(sub: Any) -> None:
    """Register `arrange batch ...` on the subcommands of the main parser (after solve and the demos)."""
    b = sub.add_parser("batch", help="many solves or demo runs: resumable, on local processes or a Ray cluster",
                       description="Run many solves or demo seeds; each run's result is one line of a JSON-lines "
                                   "file, written as the run ends. Running the same command again runs only what "
                                   "has no line yet.")
    bsub = b.add_subparsers(dest="batch_command", required=True, metavar="{solve,chess,pack,conveyor}")
    s = bsub.add_parser("solve", help="solve every problem file (folders searched) into one results file",
                        description="Solve every problem: .json files and the study's .csv / .csv.gz experiments "
                                    "(folders are searched recursively).")
    s.add_argument("paths", nargs="+", metavar="PATH", help="problem files or folders")
    s.add_argument("--out", required=True, metavar="RESULTS.jsonl", help="the results file (one JSON line a problem)")
    s.add_argument("--experiment", type=_range_arg, default=None, metavar="RANGE",
                   help="for the study's CSVs: the experiments to solve, e.g. 1000-1009 (default: all)")
    _borrow(s, sub.choices["solve"], {"help", "file", "experiment", "json", "quiet"},
            "solver options (as for arrange solve)")
    _engine_options(s, "2 x --time-limit + 30 s; none without --time-limit")
    for name in DEMO_COMMANDS:
        d = bsub.add_parser(name, help=f"run `arrange {name}` for many seeds into one folder",
                            description=f"Run `arrange {name}` once per seed; run folders DIR/{name}-SEED and "
                                        "DIR/results.jsonl with one line per seed.")
        d.add_argument("--seeds", type=_range_arg, required=True, metavar="RANGE", help="seeds, e.g. 0-99 or 0-9,42")
        d.add_argument("--out", required=True, metavar="DIR", help=f"batch folder: DIR/{name}-SEED/ and "
                                                                   "DIR/results.jsonl")
        taken = _borrow(d, sub.choices[name], {"help", "seed", "out", "quiet"},
                        f"options of arrange {name} (the same for every seed)")
        d.set_defaults(demo_forward=tuple(taken))
        _engine_options(d, f"{DEMO_KILL_AFTER:g} s")


def forwarded_options(args: argparse.Namespace, actions: Sequence[argparse.Action]) -> list[str]:
    """The demo options given (those not at their defaults) as an argument list for the single run."""
    out: list[str] = []
    for a in actions:
        v = getattr(args, a.dest)
        if v == a.default:
            continue
        opt = a.option_strings[-1]
        if a.nargs == 0:
            out.append(opt)
        else:
            out += [opt, str(v)]
    return out


def _writable_place(path: Path) -> None:
    """The file `path` can be created: its nearest existing folder is writable (nothing is created here)."""
    if path.is_dir():
        raise ValueError(f"{path}: is a folder (expected a results file)")
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"{path}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{path}: cannot write in {parent}")


def _same_params(lines: dict[str, dict[str, Any]], params: dict[str, Any], results: Path) -> None:
    """Refuse to resume a results file made with other options (the two would mix in one file)."""
    for ln in lines.values():
        old = ln.get("params")
        if old == params:
            continue
        old = old if isinstance(old, dict) else {}
        k = next((k for k in params if old.get(k) != params[k]), None) or next(iter(old), "params")
        raise ValueError(f"{results}: its line for {ln.get('key')} was made with {k} = {old.get(k)!r}, this batch "
                         f"asks for {k} = {params.get(k)!r}; give the same options, or another --out")


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def cmd_batch(args: argparse.Namespace) -> int:
    """Check everything (exit 2, nothing written), start the engine, run what has no line, print a summary."""
    from arrange.batch import jobs as J
    from arrange.batch.progress import Progress, summary
    from arrange.batch.results import ResultsError, ResultsFile, read
    from arrange.batch.run import run_batch

    prog = f"arrange batch {args.batch_command}"

    def bad(message: object) -> int:
        print(f"{prog}: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT

    notes: list[str] = []
    try:
        if args.address is not None and args.engine != "ray":
            raise ValueError("--address: names a Ray cluster to join; give --engine ray too")
        if args.batch_command == "solve":
            from arrange.solver import PulpParams, ShakingParams, SolveParams

            results_path = Path(args.out)
            params = SolveParams(method=args.method, time_limit=args.time_limit, rel_gap=args.gap, seed=args.seed,
                                 threads=args.threads, shaking=ShakingParams(args.max_orders, args.prune),
                                 pulp=PulpParams(args.solver))
            refs, notes = J.expand(args.paths, args.experiment)
            kill = args.kill_after or (2 * args.time_limit + 30.0 if args.time_limit else None)
            jobs = J.solve_jobs(refs, params, kill)
            params_doc = J.solve_params_doc(params)
        else:
            out_dir = Path(args.out)
            if out_dir.exists() and not out_dir.is_dir():
                raise ValueError(f"--out {out_dir}: exists and is not a folder")
            options = forwarded_options(args, args.demo_forward)
            _check_demo_options(args.batch_command, args.seeds[0], options)
            results_path = out_dir / "results.jsonl"
            jobs = J.demo_jobs(args.batch_command, args.seeds, out_dir, options, args.kill_after or DEMO_KILL_AFTER)
            params_doc = {"demo": args.batch_command, "options": options}
        _writable_place(results_path)
        before = read(results_path)
        _same_params(before.lines, params_doc, results_path)
    except (ValueError, ResultsError) as e:
        return bad(e)
    todo = sum(1 for j in jobs if j.key not in before.lines
               or (args.retry_errors and before.lines[j.key].get("status") == "error"))
    engine: Engine | None = None
    if todo:
        try:
            engine = _start_engine(args, min(todo, args.workers or _cores()),
                                   None if args.batch_command == "solve" else DEMO_RUNS_PER_WORKER)
        except Exception as e:  # Ray missing, or the cluster at --address cannot be joined
            return bad(f"--engine {args.engine}: {e}")
    results = ResultsFile(results_path)
    try:
        results.open()
    except ResultsError as e:
        if engine is not None:
            engine.close()
        return bad(e)
    progress = Progress(todo, quiet=args.quiet)
    for n in notes:
        progress.note(n)
    if results.repaired:
        progress.note(f"{results_path}: {results.repaired}")
    def started() -> Engine:
        assert engine is not None, "an engine is started whenever a run is left to do"
        return engine

    try:
        outcome = run_batch(jobs, results, started, retries=args.retries, retry_errors=args.retry_errors,
                            progress=progress)
    finally:
        results.close()
        if engine is not None:
            engine.close()
    mine = [outcome.lines[k] for k in outcome.keys if k in outcome.lines]
    label = "solve" if args.batch_command == "solve" else f"{args.batch_command} seeds"
    print(summary(mine, label, ran=outcome.ran, skipped=outcome.skipped, results=str(results_path),
                  wall=outcome.wall, engine=outcome.engine, engine_start=outcome.engine_start,
                  interrupted=outcome.interrupted, lost=outcome.lost, file_lines=len(outcome.lines),
                  repaired=outcome.repaired,
                  file_errors=sum(ln.get("status") == "error" for ln in outcome.lines.values())))
    if outcome.interrupted:
        return 128 + int(signal.Signals[outcome.interrupted])
    return outcome.exit_code


def _check_demo_options(command: str, seed: int, options: list[str]) -> None:
    """The demo's own checks on its options (ValueError naming the field), as `arrange COMMAND` makes them."""
    from arrange import cli

    ns = cli.build_parser().parse_args([command, "--seed", str(seed), *options])
    cli._demo_config(ns)


def _start_engine(args: argparse.Namespace, workers: int, max_tasks: int | None) -> Engine:
    """The engine of --engine: local processes (`workers` of them) or Ray (--workers, --address)."""
    if args.engine == "ray":
        from arrange.batch.ray_engine import RayEngine

        return RayEngine(args.workers, args.address, max_tasks)
    from arrange.batch.local import LocalEngine

    return LocalEngine(workers, max_tasks)
