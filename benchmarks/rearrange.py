"""Rearrangement benchmark, solver part: tiny references, mip against brute force, 32-piece chess from real games.

    .venv/bin/python benchmarks/rearrange.py --part solver [--time-limit 5] [--pick-cost 0.1] [--random 300]
    .venv/bin/python benchmarks/rearrange.py --part demo [--seeds 3] [--resort-seeds 10] [--games N] [--workers 2]

Sections: (1) the 42 tiny references by mip and brute force; (2) mip against brute force on random tiny
boards, trays and swaps; (3) chess: every game of data/rearrange/games reset to the start and set up from the
start (32 pieces, 64 squares, 32 storage spots), the joint mip within --time-limit (in process, and a fresh
`arrange solve` process on the instance file), the greedy baseline, the local-search heuristic, and a
buffers-first plan (fewest moves first, then travel: the same model with every move weighted 100 m more);
(4) one solve stopped by a tiny time limit; (5) the same columns from each game's final position to the next
game's (more pieces stand on squares other pieces need; outside the target, which covers resets and set-ups).
The chess instances of (3) are written to data/rearrange/chess/ (--write-instances). The table goes to
benchmarks/rearrange.md (--out). The demo part is added separately.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from arrange import datasets  # noqa: E402
from arrange.problem import Problem, load, save  # noqa: E402
from arrange.solver import SolveParams, check, solve  # noqa: E402
from arrange.solver.types import buffer_passes  # noqa: E402

LEX_WEIGHT = 100.0  # metres added to every move for the buffers-first objective (far above any travel here)


def _moves(tour: tuple) -> tuple[int, int]:
    """Moves and moves through a buffer (an item's earlier moves)."""
    return len(tour), buffer_passes(tour)


def part_references(lines: list[str]) -> None:
    files = sorted(datasets.path("rearrange", "tiny").glob("*.json"))
    rows = []
    for method in ("mip", "bruteforce"):
        ok = 0
        times = []
        for f in files:
            p = load(f)
            ref = p.extras["reference"]
            t = time.perf_counter()
            sol = solve(p, SolveParams(method=method))
            times.append(time.perf_counter() - t)
            if ref["status"] == "infeasible":
                ok += sol.status == "infeasible"
            else:
                ok += sol.status == "optimal" and abs(sol.cost - ref["optimal_cost"]) <= 1e-8
        rows.append(f"| {method} | {ok}/{len(files)} | {statistics.mean(times):.3f} | {max(times):.3f} |")
    lines += ["## 1. The 42 tiny references", "",
              "| method | reproduced (cost within 1e-8, or infeasible) | mean s | max s |", "|---|---|---|---|",
              *rows, ""]


def part_random(lines: list[str], count: int, seed: int) -> None:
    from arrange.solver.rearrange.samples import KINDS, random_problems

    by_kind: dict[str, list[int]] = {k: [0, 0, 0, 0, 0] for k in KINDS}  # count, equal, infeasible, buffer, mismatch
    t_mip: list[float] = []
    t_bf: list[float] = []
    for p in random_problems(seed, count):
        kind = p.name.split("_")[0]
        t = time.perf_counter()
        b = solve(p, SolveParams(method="bruteforce"))
        t_bf.append(time.perf_counter() - t)
        t = time.perf_counter()
        m = solve(p, SolveParams(method="mip"))
        t_mip.append(time.perf_counter() - t)
        row = by_kind[kind]
        row[0] += 1
        same = m.status == b.status and (b.status != "optimal" or abs(m.cost - b.cost) <= 1e-7)
        row[1] += same
        row[4] += not same
        row[2] += b.status == "infeasible"
        if b.status == "optimal" and _moves(b.tour)[1] > 0:
            row[3] += 1
    lines += [f"## 2. mip against brute force on {count} random tiny instances (seed {seed})", "",
              "Brute force: A* over every move sequence, no limit on how often an item moves.", "",
              "| kind | instances | mip equal | infeasible | optimum moves an item twice | mismatches |",
              "|---|---|---|---|---|---|"]
    for k, r in by_kind.items():
        lines.append(f"| {k} | {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} |")
    lines += ["", f"mip mean {statistics.mean(t_mip):.3f} s (max {max(t_mip):.3f}), brute force mean "
              f"{statistics.mean(t_bf):.3f} s (max {max(t_bf):.3f}).", ""]


def chess_instances(pick_cost: float) -> list[tuple[str, Problem]]:
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem

    out = []
    for f in sorted(datasets.path("rearrange", "games").glob("*.pgn")):
        fin = final_placement(f)
        for kind, (a, b) in (("reset", (fin, START_PLACEMENT)), ("setup", (START_PLACEMENT, fin))):
            name = f"{f.stem}_{kind}"
            out.append((name, rearrangement_problem(a, b, pick_cost, name).problem))
    return out


def write_instances(problems: list[tuple[str, Problem]], folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    rows = ["name,items,placeholders,pick_cost,pieces_on_board,must_move"]
    for name, p in problems:
        save(p, folder / f"{name}.json")
        on_board = sum(1 for it in p.items if it.at is not None and it.at < 64)
        must = sum(1 for i, it in enumerate(p.items) if it.at is None or not p.may_end[i, it.at])
        rows.append(f"{name},{p.n_items},{p.n_placeholders},{p.pick_cost},{on_board},{must}")
    (folder / "summary.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")


def _cli_seconds(path: Path, time_limit: float) -> tuple[float, str]:
    t = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "arrange.cli", "solve", str(path), "--json", "--time-limit",
                          str(time_limit)], capture_output=True, text=True, cwd=REPO, timeout=10 * time_limit + 120)
    return time.perf_counter() - t, out.stdout.strip()


def _lexicographic(p: Problem, time_limit: float):
    """Fewest moves first, then shortest travel: the mip model with every move weighted LEX_WEIGHT more."""
    from arrange.solver.rearrange import buffer_uses, start_plan
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.layout import Layout
    from arrange.solver.rearrange.mip import solve_events

    t = time.perf_counter()
    lay = Layout(p)
    params = SolveParams(method="mip", time_limit=time_limit)
    start = start_plan(lay, t + 0.1 * time_limit)
    model = EventModel(lay, buffer_uses(p, params), move_weight=p.pick_cost + LEX_WEIGHT)
    res = solve_events(model, params, start, t + time_limit)
    return res, time.perf_counter() - t


def game_to_game_instances(pick_cost: float) -> list[tuple[str, Problem]]:
    """From each game's final position to the next game's (in name order, the last to the first): more pieces
    stand on squares other pieces need than in a reset or a set-up, and storage pieces compete with board pieces
    for the target squares."""
    from arrange.scenes.chess_rearrange import final_placement, rearrangement_problem

    games = sorted(datasets.path("rearrange", "games").glob("*.pgn"))
    out = []
    for a, b in zip(games, games[1:] + games[:1], strict=True):
        name = f"{a.stem}_to_{b.stem}"
        out.append((name, rearrangement_problem(final_placement(a), final_placement(b), pick_cost, name).problem))
    return out


def part_chess(lines: list[str], pick_cost: float, time_limit: float, folder: Path) -> None:
    problems = chess_instances(pick_cost)
    title = f"## 3. Chess: {len(problems)} rearrangements of 32 pieces from {len(problems) // 2} games"
    _chess_table(lines, problems, title, pick_cost, time_limit, folder, target=True)


def part_game_to_game(lines: list[str], pick_cost: float, time_limit: float) -> None:
    problems = game_to_game_instances(pick_cost)
    with tempfile.TemporaryDirectory() as tmp:
        write_instances(problems, Path(tmp))
        _chess_table(lines, problems, f"## 5. Chess: {len(problems)} rearrangements from one game's final position "
                     "to another's", pick_cost, time_limit, Path(tmp), target=False)


def _chess_table(lines: list[str], problems: list[tuple[str, Problem]], title: str, pick_cost: float,
                 time_limit: float, folder: Path, target: bool) -> None:
    rows = []
    t_in: list[float] = []
    t_cli: list[float] = []
    proven = 0
    saving_greedy: list[float] = []
    saving_lex: list[float] = []
    for name, p in problems:
        t = time.perf_counter()
        sol = solve(p, SolveParams(method="mip", time_limit=time_limit))
        t_in.append(time.perf_counter() - t)
        proven += sol.status == "optimal"
        cli_s, _ = _cli_seconds(folder / f"{name}.json", time_limit)
        t_cli.append(cli_s)
        g = solve(p, SolveParams(method="greedy"))
        h = solve(p, SolveParams(method="heuristic", time_limit=time_limit))
        lex, lex_s = _lexicographic(p, time_limit)
        lex_cost = check(p, lex.tour).cost if lex.tour else float("nan")
        lex_moves = _moves(lex.tour) if lex.tour else (0, 0)
        mv, buf = _moves(sol.tour)
        gmv, gbuf = _moves(g.tour) if g.tour else (0, 0)
        saving_greedy.append(1 - sol.cost / g.cost)
        saving_lex.append(1 - sol.cost / lex_cost)
        rows.append(f"| {name} | {sol.status} | {sol.cost:.4f} | {sol.bound:.4f} | {100 * sol.gap:.2f} | "
                    f"{mv} ({buf}) | {t_in[-1]:.2f} | {cli_s:.2f} | {g.cost:.4f} | {gmv} ({gbuf}) | {h.cost:.4f} | "
                    f"{lex_cost:.4f} | {lex_moves[0]} ({lex_moves[1]}) | {'yes' if lex.proven else 'no'} |")
    lines += [title,
              "",
              f"pick_cost {pick_cost} m per move, tool from and back to (0.25, 0.0), 64 squares (targets typed and "
              "filled, the others buffers that end empty) and 32 storage spots. Every solve limited to "
              f"{time_limit:g} s. Moves in brackets: moves through a buffer. `cli s`: a fresh `arrange solve FILE "
              "--json` process (import, load, solve). Buffers-first: fewest moves, then travel, same limit.", "",
              "| instance | mip status | cost | bound | gap % | moves (buffer) | s | cli s | greedy cost "
              "| greedy moves | heuristic cost | buffers-first cost | its moves | proven |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|", *rows, "",
              f"Proven optimal within {time_limit:g} s: {proven} of {len(problems)}. mip time in process: mean "
              f"{statistics.mean(t_in):.2f} s, median {statistics.median(t_in):.2f} s, max {max(t_in):.2f} s; fresh "
              f"process: mean {statistics.mean(t_cli):.2f} s, median {statistics.median(t_cli):.2f} s, max "
              f"{max(t_cli):.2f} s.", "",
              f"The mip's plan is {100 * statistics.mean(saving_greedy):.1f} % cheaper than the greedy baseline on "
              f"average (median {100 * statistics.median(saving_greedy):.1f} %, max "
              f"{100 * max(saving_greedy):.1f} %) and {100 * statistics.mean(saving_lex):.2f} % cheaper than the "
              "buffers-first plan (mean).", ""]
    if target:
        lines += ["Target (every instance proven optimal, mean at most 1 s, max at most 5 s): "
                  + ("met." if proven == len(problems) and statistics.mean(t_in) <= 1 and max(t_in) <= 5 else
                     f"not met ({proven} of {len(problems)} proven within the limit)."), ""]


def part_time_limit(lines: list[str], pick_cost: float) -> None:
    problems = dict(chess_instances(pick_cost))
    name = "evergreen_1852_reset"
    sol = solve(problems[name], SolveParams(method="mip", time_limit=0.5))
    lines += ["## 4. Stopped by the time limit", "",
              f"`{name}` with a 0.5 s limit: status {sol.status}, cost {sol.cost:.4f}, bound {sol.bound:.4f}, "
              f"gap {100 * sol.gap:.2f} % ({sol.message or 'no message'}).", ""]


def main() -> int:
    if "--part" in sys.argv and sys.argv[sys.argv.index("--part") + 1:][:1] == ["demo"]:
        import rearrange_demos

        rest = sys.argv[sys.argv.index("--part") + 2:]
        return int(rearrange_demos.main(rest[1:] if rest[:1] == ["--"] else rest))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--part", choices=("solver", "demo"), default="solver",
                    help="solver: the tables of benchmarks/rearrange.md; demo: the end-to-end demos "
                         "(benchmarks/rearrange_demos.py, its options after --)")
    ap.add_argument("--time-limit", type=float, default=5.0, help="seconds per chess solve (default 5)")
    ap.add_argument("--pick-cost", type=float, default=0.1, help="pick_cost of the chess instances, m (default 0.1)")
    ap.add_argument("--random", type=int, default=300, help="random tiny instances against brute force")
    ap.add_argument("--seed", type=int, default=20261215)
    ap.add_argument("--write-instances", action="store_true", help="write data/rearrange/chess/ first")
    ap.add_argument("--chess-only", action="store_true", help="only the chess sections (3 and 4)")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "rearrange.md"))
    args = ap.parse_args()
    folder = REPO / "data" / "rearrange" / "chess"
    if args.write_instances or not folder.is_dir():
        write_instances(chess_instances(args.pick_cost), folder)
    stored = load(sorted(folder.glob("*.json"))[0]).pick_cost
    with tempfile.TemporaryDirectory() as tmp:
        if stored != args.pick_cost:  # the fresh processes must solve these instances, not the stored ones
            folder = Path(tmp)
            write_instances(chess_instances(args.pick_cost), folder)
        lines = ["# Rearrangement benchmark (solver part)", "",
                 f"`.venv/bin/python benchmarks/rearrange.py --part solver --time-limit {args.time_limit:g} "
                 f"--pick-cost {args.pick_cost:g} " + ("--chess-only" if args.chess_only else f"--random {args.random}")
                 + (f" --out benchmarks/{Path(args.out).name}" if Path(args.out).name != "rearrange.md" else "")
                 + "` (2 shared cores; times are wall clock).", ""]
        t0 = time.perf_counter()
        if not args.chess_only:
            part_references(lines)
            part_random(lines, args.random, args.seed)
        part_chess(lines, args.pick_cost, args.time_limit, folder)
        part_time_limit(lines, args.pick_cost)
        part_game_to_game(lines, args.pick_cost, args.time_limit)
    lines.append(f"Whole run: {time.perf_counter() - t0:.0f} s.")
    Path(args.out).write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
