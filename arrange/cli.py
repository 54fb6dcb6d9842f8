"""The `arrange` command line: `arrange solve FILE` (and the demos, as they land).

Exit codes: 0 a tour was found, 1 no tour (infeasible or the solver failed), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from arrange.problem import Problem, ProblemError, load, load_author_csv

EXIT_OK, EXIT_NO_TOUR, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse with exit code 2 and the message on stderr (its default too, stated here on purpose)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return v


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return v


def _gap(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a relative gap such as 0.001, got {text!r}") from None
    if not 0 <= v < 1:
        raise argparse.ArgumentTypeError(f"expected 0 <= gap < 1, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    from arrange.solver.types import METHODS

    parser = _Parser(prog="arrange", description="Tabletop-arm arrangement with an exact assignment-routing solver.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("solve", help="solve an arrange-problem/1 file (or one experiment of the study's CSV)")
    s.add_argument("file", help="problem file: .json (arrange-problem/1) or .csv (with --experiment)")
    s.add_argument("--method", choices=METHODS, default="mip", help="solver (default: mip, exact with HiGHS)")
    s.add_argument("--solver", default="CBC", help="with --method pulp: the PuLP solver (CBC, HiGHS, GUROBI, ...)")
    s.add_argument("--time-limit", type=_positive_float, default=None, metavar="S", help="stop after S seconds")
    s.add_argument("--gap", type=_gap, default=0.0, help="relative gap at which to stop (default 0: prove optimality)")
    s.add_argument("--seed", type=_nonneg_int, default=0, help="random seed of the solver (default 0)")
    s.add_argument("--threads", type=int, default=1, help="solver threads (default 1)")
    s.add_argument("--experiment", type=int, default=None, help="for .csv files: the Experiment number, e.g. 1003")
    s.add_argument("--max-orders", type=int, default=2_000_000, help="shaking: refuse more item orders than this")
    s.add_argument("--prune", action="store_true", help="shaking: skip orders by a lower bound")
    s.add_argument("--json", action="store_true", help="print the answer as JSON")
    return parser


def _read_problem(args: argparse.Namespace) -> Problem:
    path = Path(args.file)
    if path.suffix.lower() == ".csv":
        if args.experiment is None:
            raise ProblemError(f"{path}: a CSV of the study holds many experiments; choose one with --experiment N")
        return load_author_csv(path, args.experiment)
    if args.experiment is not None:
        raise ProblemError(f"{path}: --experiment applies to the study's .csv files only")
    return load(path)


def _table(problem: Problem, sol_dict: dict[str, object]) -> str:
    lines = []
    name = problem.name or "problem"
    lines.append(f"{name}: {problem.n_items} items, {problem.n_placeholders} placeholders, "
                 f"{len(problem.types)} type(s), {len(problem.sections)} section(s)")
    tour = sol_dict["tour"]
    assert isinstance(tour, list)
    if tour:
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


def cmd_solve(args: argparse.Namespace) -> int:
    from arrange.solver import SolveParams, SolverError, solve

    try:
        problem = _read_problem(args)
        params = SolveParams(method=args.method, solver=args.solver, time_limit=args.time_limit, rel_gap=args.gap,
                             seed=args.seed, threads=args.threads, max_orders=args.max_orders, prune=args.prune)
    except (ProblemError, ValueError) as e:
        print(f"arrange solve: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        sol = solve(problem, params)
    except SolverError as e:
        print(f"arrange solve: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    d = sol.to_dict()
    print(json.dumps(d) if args.json else _table(problem, d))
    return EXIT_OK if sol.status in ("optimal", "feasible") else EXIT_NO_TOUR


COMMANDS = {"solve": cmd_solve}


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return COMMANDS[args.command](args)


if __name__ == "__main__":
    raise SystemExit(main())
