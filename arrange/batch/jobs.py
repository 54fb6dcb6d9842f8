"""The jobs of a batch: problem files (folders expanded, the study's CSVs by experiment) and demo seeds."""

from __future__ import annotations

import functools
import gzip
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arrange.batch.ranges import format_range
from arrange.batch.run import InputError, Job
from arrange.batch.tasks import DemoTask, SolveTask, demo_one, solve_one
from arrange.problem import AUTHOR_COLUMNS, ProblemError, load, load_author_all

SOLVE_FIELDS = ("key", "file", "experiment", "name", "status", "cost", "bound", "gap", "seconds", "method", "tour",
                "error", "attempts", "wall")
DEMO_FIELDS = ("key", "seed", "demo", "folder", "status", "correct", "exit_code", "wall", "moves_placed", "moves",
               "tour_cost", "greedy_cost", "solve_status", "reason", "error", "attempts")


class BatchArgError(ValueError):
    """A path or range on the command line is wrong; the message names it (exit 2, nothing written)."""


def _kind(path: Path) -> str | None:
    name = path.name.lower()
    if name.endswith(".json"):
        return "json"
    if name.endswith((".csv", ".csv.gz")):
        return "csv"
    return None


def _is_study_csv(path: Path) -> bool:
    """Whether the file's first line is the study's header (a folder may hold other CSVs, e.g. summaries)."""
    try:
        opener = gzip.open if path.name.lower().endswith(".gz") else open
        with opener(path, "rt", encoding="utf-8", newline="") as f:  # type: ignore[operator]
            first = f.readline()
    except (OSError, EOFError, UnicodeDecodeError):
        return True  # unreadable: let the loader say why, as an error line
    return tuple(h.strip() for h in first.strip().split(",")) == AUTHOR_COLUMNS


@dataclass(frozen=True)
class ProblemRef:
    """One problem of a batch: a JSON file, or one experiment of a study CSV; `error` if it cannot be read."""

    key: str
    file: str
    experiment: int | None
    error: str | None = None


def expand(paths: Sequence[str], experiments: tuple[int, ...] | None) -> tuple[list[ProblemRef], list[str]]:
    """The problems named by files and folders (searched recursively, hidden ones left out), and notes.

    A CSV found in a folder without the study's header is skipped with a note; one named on the command
    line becomes an error line, like a malformed JSON file. Experiments asked for but not in a CSV are a
    BatchArgError, as are missing paths and files of other kinds.
    """
    found: list[tuple[Path, bool]] = []
    for text in paths:
        p = Path(text)
        if not p.exists():
            raise BatchArgError(f"{text}: no such file or folder")
        if p.is_dir():
            files = sorted(f for f in p.rglob("*") if f.is_file() and _kind(f) is not None
                           and not any(part.startswith(".") for part in f.relative_to(p).parts))
            if not files:
                raise BatchArgError(f"{text}: the folder holds no .json, .csv or .csv.gz problem file")
            found += [(f, False) for f in files]
        elif _kind(p) is None:
            raise BatchArgError(f"{text}: not a problem file (expected .json, or the study's .csv / .csv.gz)")
        else:
            found.append((p, True))
    refs: list[ProblemRef] = []
    notes: list[str] = []
    csvs = 0
    for path, explicit in found:
        file = str(path.resolve())
        if _kind(path) == "json":
            refs.append(ProblemRef(file, file, None))
            continue
        if not explicit and not _is_study_csv(path):
            notes.append(f"skipped {path}: not one of the study's CSV files (header is not {','.join(AUTHOR_COLUMNS)})")
            continue
        csvs += 1
        try:
            have = sorted(load_author_all(path))
        except ProblemError as e:
            refs += ([ProblemRef(f"{file}#{x}", file, x, str(e)) for x in experiments] if experiments
                     else [ProblemRef(file, file, None, str(e))])
            continue
        if experiments is not None:
            missing = sorted(set(experiments) - set(have))
            if missing:
                raise BatchArgError(f"--experiment {format_range(missing)}: not in {path} "
                                    f"(it has experiments {format_range(have)})")
        refs += [ProblemRef(f"{file}#{x}", file, x) for x in (have if experiments is None else experiments)]
    if experiments is not None and csvs == 0:
        raise BatchArgError("--experiment: applies to the study's .csv / .csv.gz files, and none was given")
    if not refs:
        raise BatchArgError("no problem to solve in " + ", ".join(paths))
    seen: set[str] = set()
    unique = [r for r in refs if not (r.key in seen or seen.add(r.key))]  # type: ignore[func-returns-value]
    return unique, notes


@functools.lru_cache(maxsize=2)
def _study_table(file: str) -> dict[int, Any]:
    return load_author_all(file)


def _prepare_solve(ref: ProblemRef, params: Any) -> SolveTask:
    if ref.error is not None:
        raise InputError(ref.error)
    try:
        if ref.experiment is None:
            return SolveTask(load(ref.file), params)
        return SolveTask(_study_table(ref.file)[ref.experiment], params)
    except ProblemError as e:
        raise InputError(str(e)) from None
    except KeyError:
        raise InputError(f"{ref.file}: Experiment {ref.experiment} not in the file any more") from None


def solve_params_doc(params: Any) -> dict[str, Any]:
    """The parameters a results line records (and a resumed batch must share)."""
    return {"method": params.method, "solver": params.pulp.solver, "time_limit": params.time_limit,
            "gap": params.rel_gap, "seed": params.seed, "threads": params.threads,
            "max_orders": params.shaking.max_orders, "prune": params.shaking.prune}


def solve_jobs(refs: Sequence[ProblemRef], params: Any, wall_limit: float | None) -> list[Job]:
    """One job per problem: solve it with `params` (arrange.solver.SolveParams)."""
    doc = solve_params_doc(params)
    return [Job(key=r.key, base={"key": r.key, "file": r.file, "experiment": r.experiment, "method": params.method,
                                 "params": doc},
                prepare=functools.partial(_prepare_solve, r, params), fn=solve_one, wall_limit=wall_limit,
                fields=SOLVE_FIELDS)
            for r in refs]


def demo_jobs(command: str, seeds: Sequence[int], out_dir: Path, options: Sequence[str],
              wall_limit: float | None) -> list[Job]:
    """One job per seed: `arrange COMMAND --seed S --out OUT_DIR/COMMAND-S --quiet OPTIONS...`."""
    out_dir = out_dir.resolve()
    doc = {"demo": command, "options": list(options)}
    jobs = []
    for s in seeds:
        key = f"{command}-{s}"
        folder = out_dir / key
        argv = (command, "--seed", str(s), "--out", str(folder), "--quiet", *options)
        jobs.append(Job(key=key, base={"key": key, "seed": s, "demo": command, "folder": key, "params": doc},
                        prepare=functools.partial(DemoTask, argv, str(folder)), fn=demo_one, wall_limit=wall_limit,
                        fields=DEMO_FIELDS))
    return jobs
