"""The joint assignment-routing problem: a frozen, validated `Problem` and its files.

A problem has items (position, type, section), placeholders (position, type), a
start and an end point. `load`/`save` read and write `arrange-problem/1` JSON;
`load_author_csv` reads one experiment of the earlier study's single-type CSVs.

Rearrangement (optional fields): an item may stand `at` a placeholder at the start, a placeholder
of type `"*"` takes any item, `fill` spots must hold an item at the end, `keep_empty` spots must end
empty, and `pick_cost` is added once per move. A problem that uses `at`, `"*"`, `fill` or
`keep_empty` is a rearrangement problem (`is_rearrangement`): items may move more than once and may
stay where they stand. `pick_cost` alone changes no rule (every item moves once; the cost grows by
`pick_cost` per move).
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

FORMAT = "arrange-problem/1"
DEFAULT_TYPE = ""  # the one shared type when a file leaves `type` out
ANY_TYPE = "*"  # a placeholder type that takes an item of any type (storage, a free square)


class ProblemError(ValueError):
    """A problem or problem file is invalid; the message names the field and value."""


@dataclass(frozen=True)
class Item:
    """An object to move: where it lies, what it is, and its time-frame section."""

    pos: tuple[float, ...]
    type: str = DEFAULT_TYPE
    section: int = 0
    at: int | None = None  # the placeholder it stands on at the start; None: it lies free at `pos`


@dataclass(frozen=True)
class Placeholder:
    """A target spot (square, compartment) that takes at most one item of its type (any type for "*")."""

    pos: tuple[float, ...]
    type: str = DEFAULT_TYPE
    fill: bool = False  # must hold an item at the end (a target square)
    keep_empty: bool = False  # may hold an item only for a while (a buffer); empty at the end


@dataclass(frozen=True)
class Problem:
    """A validated instance; build it with `Problem.create` or `load`.

    Distances are Euclidean in the coordinates' units. Arrays derived from the
    items and placeholders are cached and read-only.
    """

    items: tuple[Item, ...]
    placeholders: tuple[Placeholder, ...]
    start: tuple[float, ...]
    end: tuple[float, ...]
    name: str = ""
    extras: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)
    pick_cost: float = 0.0  # added once per move, in the unit of distance

    def __post_init__(self) -> None:
        _validate(self)

    @staticmethod
    def create(
        items: Iterable[Item | Mapping[str, Any]],
        placeholders: Iterable[Placeholder | Mapping[str, Any]],
        start: Sequence[float],
        end: Sequence[float] | None = None,
        name: str = "",
        pick_cost: Any = 0.0,
    ) -> Problem:
        """Build a problem from items/placeholders given as dataclasses or dicts."""
        its = tuple(_as_item(x, f"items[{k}]") for k, x in enumerate(items))
        phs = tuple(_as_placeholder(x, f"placeholders[{k}]") for k, x in enumerate(placeholders))
        st = _as_pos(start, "start")
        en = st if end is None else _as_pos(end, "end")
        return Problem(its, phs, st, en, name, pick_cost=_as_pick_cost(pick_cost))

    # --- derived views -------------------------------------------------
    @property
    def n_items(self) -> int:
        return len(self.items)

    @property
    def n_placeholders(self) -> int:
        return len(self.placeholders)

    @property
    def dim(self) -> int:
        return len(self.start)

    @cached_property
    def item_xy(self) -> np.ndarray:
        """Item positions, shape (n, dim), read-only."""
        return _frozen(np.array([it.pos for it in self.items], dtype=float))

    @cached_property
    def place_xy(self) -> np.ndarray:
        """Placeholder positions, shape (m, dim), read-only."""
        return _frozen(np.array([ph.pos for ph in self.placeholders], dtype=float))

    @cached_property
    def types(self) -> tuple[str, ...]:
        """The distinct item types, sorted."""
        return tuple(sorted({it.type for it in self.items}))

    @cached_property
    def sections(self) -> tuple[int, ...]:
        """The distinct sections, in the order they must be handled."""
        return tuple(sorted({it.section for it in self.items}))

    @cached_property
    def item_section_rank(self) -> np.ndarray:
        """For each item the rank (0, 1, ...) of its section among `sections`."""
        rank = {s: k for k, s in enumerate(self.sections)}
        return _frozen(np.array([rank[it.section] for it in self.items], dtype=np.int64))

    @cached_property
    def compatible(self) -> np.ndarray:
        """Boolean matrix (n, m): item i may go into placeholder p (same type)."""
        it = np.array([x.type for x in self.items], dtype=object)
        ph = np.array([x.type for x in self.placeholders], dtype=object)
        return _frozen(it[:, None] == ph[None, :])

    @cached_property
    def d_item_place(self) -> np.ndarray:
        """Distance item i -> placeholder p, shape (n, m)."""
        return _frozen(_dist(self.item_xy, self.place_xy))

    @cached_property
    def d_start_item(self) -> np.ndarray:
        return _frozen(_dist(np.array([self.start]), self.item_xy)[0])

    @cached_property
    def d_place_end(self) -> np.ndarray:
        return _frozen(_dist(self.place_xy, np.array([self.end]))[:, 0])

    @property
    def is_single_type(self) -> bool:
        return len({it.type for it in self.items} | {p.type for p in self.placeholders}) == 1

    @cached_property
    def is_rearrangement(self) -> bool:
        """True when the problem uses `at`, `"*"`, `fill` or `keep_empty` (the rules of a rearrangement)."""
        return any(it.at is not None for it in self.items) or any(
            ph.type == ANY_TYPE or ph.fill or ph.keep_empty for ph in self.placeholders)

    @cached_property
    def may_stand(self) -> np.ndarray:
        """Boolean matrix (n, m): item i may be placed on placeholder p (its own type or "*")."""
        it = np.array([x.type for x in self.items], dtype=object)
        ph = np.array([x.type for x in self.placeholders], dtype=object)
        return _frozen((it[:, None] == ph[None, :]) | (ph == ANY_TYPE)[None, :])

    @cached_property
    def may_end(self) -> np.ndarray:
        """Boolean matrix (n, m): item i may stand on placeholder p at the end (`may_stand`, not `keep_empty`)."""
        keep = np.array([ph.keep_empty for ph in self.placeholders], dtype=bool)
        return _frozen(self.may_stand & ~keep[None, :])

    def with_name(self, name: str) -> Problem:
        return Problem(self.items, self.placeholders, self.start, self.end, name, self.extras, self.pick_cost)

    def to_dict(self) -> dict[str, Any]:
        """The `arrange-problem/1` document of this problem (types/sections left out when trivial,
        the rearrangement fields only where they are set)."""
        typed = not self.is_single_type or any(it.type != DEFAULT_TYPE for it in self.items)
        sectioned = any(it.section != 0 for it in self.items)
        items = []
        for it in self.items:
            d: dict[str, Any] = {"pos": list(it.pos)}
            if typed:
                d["type"] = it.type
            if sectioned:
                d["section"] = it.section
            if it.at is not None:
                d["at"] = it.at
            items.append(d)
        phs = []
        for ph in self.placeholders:
            d = {"pos": list(ph.pos)}
            if typed:
                d["type"] = ph.type
            if ph.fill:
                d["fill"] = True
            if ph.keep_empty:
                d["keep_empty"] = True
            phs.append(d)
        doc: dict[str, Any] = {
            "format": FORMAT,
            "name": self.name,
            "units": "m",
            "start": list(self.start),
            "end": list(self.end),
        }
        if self.pick_cost != 0.0:
            doc["pick_cost"] = self.pick_cost
        doc["items"] = items
        doc["placeholders"] = phs
        for k, v in self.extras.items():
            doc.setdefault(k, v)
        return doc


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    diff = a[:, None, :] - b[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))


def _as_pos(v: Any, where: str) -> tuple[float, ...]:
    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence | np.ndarray):
        raise ProblemError(f"{where}: expected a list of 2 or 3 numbers, got {v!r}")
    if len(v) not in (2, 3):
        raise ProblemError(f"{where}: expected 2 or 3 coordinates, got {len(v)} ({list(v)!r})")
    out = []
    for c in v:
        if isinstance(c, bool) or not isinstance(c, int | float | np.floating | np.integer):
            raise ProblemError(f"{where}: coordinate {c!r} is not a number")
        f = float(c)
        if not math.isfinite(f):
            raise ProblemError(f"{where}: coordinate {c!r} is not finite")
        out.append(f)
    return tuple(out)


def _as_type(v: Any, where: str) -> str:
    if not isinstance(v, str):
        raise ProblemError(f"{where}.type: expected a string, got {v!r}")
    return v


def _as_section(v: Any, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer):
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        else:
            raise ProblemError(f"{where}.section: expected a non-negative integer, got {v!r}")
    if v < 0:
        raise ProblemError(f"{where}.section: expected a non-negative integer, got {v!r}")
    return int(v)


def _as_at(v: Any, where: str) -> int | None:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, int | np.integer):
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        else:
            raise ProblemError(f"{where}.at: expected the index of a placeholder (an integer), got {v!r}")
    return int(v)


def _as_flag(v: Any, where: str, name: str) -> bool:
    if not isinstance(v, bool | np.bool_):
        raise ProblemError(f"{where}.{name}: expected true or false, got {v!r}")
    return bool(v)


def _as_pick_cost(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer) \
            or not math.isfinite(float(v)) or float(v) < 0:
        raise ProblemError(f"pick_cost: expected a non-negative finite number, got {v!r}")
    return float(v)


def _as_item(x: Item | Mapping[str, Any], where: str) -> Item:
    if isinstance(x, Item):
        return Item(_as_pos(x.pos, f"{where}.pos"), _as_type(x.type, where), _as_section(x.section, where),
                    _as_at(x.at, where))
    if not isinstance(x, Mapping):
        raise ProblemError(f"{where}: expected an object with 'pos', got {x!r}")
    if "pos" not in x:
        raise ProblemError(f"{where}: missing field 'pos'")
    return Item(
        _as_pos(x["pos"], f"{where}.pos"),
        _as_type(x.get("type", DEFAULT_TYPE), where),
        _as_section(x.get("section", 0), where),
        _as_at(x.get("at"), where),
    )


def _as_placeholder(x: Placeholder | Mapping[str, Any], where: str) -> Placeholder:
    if isinstance(x, Placeholder):
        return Placeholder(_as_pos(x.pos, f"{where}.pos"), _as_type(x.type, where),
                           _as_flag(x.fill, where, "fill"), _as_flag(x.keep_empty, where, "keep_empty"))
    if not isinstance(x, Mapping):
        raise ProblemError(f"{where}: expected an object with 'pos', got {x!r}")
    if "pos" not in x:
        raise ProblemError(f"{where}: missing field 'pos'")
    return Placeholder(_as_pos(x["pos"], f"{where}.pos"), _as_type(x.get("type", DEFAULT_TYPE), where),
                       _as_flag(x.get("fill", False), where, "fill"),
                       _as_flag(x.get("keep_empty", False), where, "keep_empty"))


def _validate(p: Problem) -> None:
    if not p.items:
        raise ProblemError("items: the problem is empty (no items to move)")
    if not p.placeholders:
        raise ProblemError("placeholders: there are no placeholders")
    dim = len(p.start)
    points = [("start", p.start), ("end", p.end)]
    points += [(f"items[{k}].pos", it.pos) for k, it in enumerate(p.items)]
    points += [(f"placeholders[{k}].pos", ph.pos) for k, ph in enumerate(p.placeholders)]
    for where, pos in points:
        _as_pos(pos, where)
        if len(pos) != dim:
            raise ProblemError(
                f"{where}: has {len(pos)} coordinates but start has {dim}; mixed 2D/3D positions"
            )
    for k, it in enumerate(p.items):
        _as_type(it.type, f"items[{k}]")
        _as_section(it.section, f"items[{k}]")
        if it.at is not None and (isinstance(it.at, bool) or not isinstance(it.at, int | np.integer)):
            raise ProblemError(f"items[{k}].at: expected the index of a placeholder (an integer), got {it.at!r}")
    for k, ph in enumerate(p.placeholders):
        _as_type(ph.type, f"placeholders[{k}]")
        _as_flag(ph.fill, f"placeholders[{k}]", "fill")
        _as_flag(ph.keep_empty, f"placeholders[{k}]", "keep_empty")
    _as_pick_cost(p.pick_cost)
    if p.is_rearrangement:
        _validate_rearrangement(p)
        return
    need = Counter(it.type for it in p.items)
    have = Counter(ph.type for ph in p.placeholders)
    for t, n in sorted(need.items()):
        if have[t] == 0:
            raise ProblemError(f"placeholders: type {t!r} has {n} item(s) but no placeholder")
        if have[t] < n:
            raise ProblemError(
                f"placeholders: type {t!r} has {n} items but only {have[t]} placeholders"
            )


def _rearrangement_field(p: Problem) -> str:
    """The first rearrangement field a problem uses, as its path in the file (for messages)."""
    k = next((k for k, it in enumerate(p.items) if it.at is not None), None)
    if k is not None:
        return f"items[{k}].at"
    for k, ph in enumerate(p.placeholders):
        for name, used in (("type", ph.type == ANY_TYPE), ("fill", ph.fill), ("keep_empty", ph.keep_empty)):
            if used:
                return f"placeholders[{k}].{name}"
    return "rearrangement fields"


def _validate_rearrangement(p: Problem) -> None:
    """The rules of the optional fields: `at` in range and unique, flags not both set, no sections,
    and room at the end for every item (placeholders of its type or "*" that need not end empty)."""
    m = p.n_placeholders
    holder: dict[int, int] = {}
    for k, it in enumerate(p.items):
        if it.type == ANY_TYPE:
            raise ProblemError(f"items[{k}].type: {ANY_TYPE!r} is reserved for placeholders that take any item")
        if it.at is None:
            continue
        if not 0 <= it.at < m:
            raise ProblemError(f"items[{k}].at: placeholder {it.at} is out of range 0..{m - 1}")
        if it.at in holder:
            raise ProblemError(f"items[{k}].at: placeholder {it.at} already holds items[{holder[it.at]}]")
        holder[it.at] = k
    for k, ph in enumerate(p.placeholders):
        if ph.fill and ph.keep_empty:
            raise ProblemError(f"placeholders[{k}]: 'fill' and 'keep_empty' are both true "
                               "(a spot cannot be both a target and a buffer)")
    if len({it.section for it in p.items}) > 1:
        low = min(it.section for it in p.items)
        k = next(k for k, it in enumerate(p.items) if it.section != low)
        raise ProblemError(f"items[{k}].section: {p.items[k].section} (other items are in section {low}) is not "
                           f"supported together with {_rearrangement_field(p)} (time-frame sections apply to "
                           "problems without rearrangement fields)")
    need = Counter(it.type for it in p.items)
    ends = Counter(ph.type for ph in p.placeholders if not ph.keep_empty)
    spare = ends[ANY_TYPE]
    short = 0
    for t, n in sorted(need.items()):
        if ends[t] + spare == 0:
            raise ProblemError(f"placeholders: type {t!r} has {n} item(s) but no placeholder of type {t!r} or "
                               f"{ANY_TYPE!r} where it may end (not keep_empty)")
        if ends[t] + spare < n:
            raise ProblemError(f"placeholders: type {t!r} has {n} items but only {ends[t] + spare} placeholders "
                               f"of type {t!r} or {ANY_TYPE!r} where they may end (not keep_empty)")
        short += max(0, n - ends[t])
    if short > spare:
        raise ProblemError(f"placeholders: {short} items find no placeholder of their own type at the end and "
                           f"need one of type {ANY_TYPE!r}, but only {spare} such placeholders may hold an item "
                           "at the end (not keep_empty)")


# --- files ---------------------------------------------------------------


def from_dict(doc: Any, source: str = "<problem>") -> Problem:
    """Build a problem from a parsed `arrange-problem/1` document."""
    if not isinstance(doc, Mapping):
        raise ProblemError(f"{source}: expected a JSON object at the top level")
    fmt = doc.get("format")
    if fmt is None:
        raise ProblemError(f"{source}: missing field 'format' (expected {FORMAT!r})")
    if fmt != FORMAT:
        raise ProblemError(f"{source}: format: unknown format version {fmt!r} (expected {FORMAT!r})")
    for key in ("start", "items", "placeholders"):
        if key not in doc:
            raise ProblemError(f"{source}: missing field {key!r}")
    for key in ("items", "placeholders"):
        if not isinstance(doc[key], list):
            raise ProblemError(f"{source}: {key}: expected a list, got {type(doc[key]).__name__}")
    name = doc.get("name", Path(source).stem)
    try:
        prob = Problem.create(doc["items"], doc["placeholders"], doc["start"], doc.get("end"), str(name),
                              doc.get("pick_cost", 0.0))
    except ProblemError as e:
        raise ProblemError(f"{source}: {e}") from None
    extras = {k: v for k, v in doc.items() if k == "reference"}
    return Problem(prob.items, prob.placeholders, prob.start, prob.end, prob.name, extras, prob.pick_cost)


def load(path: str | os.PathLike[str]) -> Problem:
    """Read an `arrange-problem/1` JSON file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise ProblemError(f"{path}: cannot read: {e.strerror}") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise ProblemError(f"{path}: malformed JSON at line {e.lineno} column {e.colno}: {e.msg}") from None
    return from_dict(doc, str(path))


def dumps(problem: Problem) -> str:
    """The problem as `arrange-problem/1` text, one item or placeholder per line."""
    doc = problem.to_dict()
    lines = ["{"]
    head = [k for k in doc if k not in ("items", "placeholders")]
    for k in head:
        lines.append(f" {json.dumps(k)}: {json.dumps(doc[k])},")
    for key in ("items", "placeholders"):
        rows = [f"  {json.dumps(r)}" for r in doc[key]]
        tail = "," if key == "items" else ""
        lines.append(f' "{key}": [\n' + ",\n".join(rows) + f"\n ]{tail}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def save(problem: Problem, path: str | os.PathLike[str]) -> None:
    """Write the problem atomically (a temporary file renamed into place)."""
    write_text_atomic(Path(path), dumps(problem))


def write_text_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` so that readers never see a half-written file."""
    import tempfile  # loaded when writing, not by every reader

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; the file gets the mode a plain open would give
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# --- the earlier study's CSV files ---------------------------------------

AUTHOR_COLUMNS = ("Experiment", "Egg_ID", "pX", "pY", "tX", "tY")


def load_author_csv(path: str | os.PathLike[str], experiment: int) -> Problem:
    """One experiment of the study's CSV: items (pX, pY), placeholders (tX, tY), start = end = (0, 0)."""
    path = Path(path)
    table = _read_author_csv(path)
    if experiment not in table:
        some = ", ".join(str(e) for e in list(table)[:5])
        raise ProblemError(f"{path}: Experiment {experiment} not in file (it has {some}, ...)")
    rows = table[experiment]
    items = [Item((r[0], r[1])) for r in rows]
    phs = [Placeholder((r[2], r[3])) for r in rows]
    try:
        return Problem(tuple(items), tuple(phs), (0.0, 0.0), (0.0, 0.0), f"{path.stem}#{experiment}")
    except ProblemError as e:
        raise ProblemError(f"{path}: Experiment {experiment}: {e}") from None


def load_author_all(path: str | os.PathLike[str]) -> dict[int, Problem]:
    """Every experiment of one of the study's CSV files, keyed by experiment number."""
    path = Path(path)
    return {
        e: Problem(
            tuple(Item((r[0], r[1])) for r in rows),
            tuple(Placeholder((r[2], r[3])) for r in rows),
            (0.0, 0.0),
            (0.0, 0.0),
            f"{path.stem}#{e}",
        )
        for e, rows in _read_author_csv(path).items()
    }


def _read_author_csv(path: Path) -> dict[int, list[tuple[float, float, float, float]]]:
    import csv
    import gzip

    try:
        f = (gzip.open(path, "rt", newline="", encoding="utf-8") if path.name.lower().endswith(".gz")  # noqa: SIM115
             else path.open(newline="", encoding="utf-8"))
    except OSError as e:
        raise ProblemError(f"{path}: cannot read: {e.strerror}") from None
    try:
        with f:
            return _parse_author_rows(path, csv.reader(f))
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise ProblemError(f"{path}: not a readable CSV (or gzip-compressed CSV) file: {e}") from None


def _parse_author_rows(path: Path, reader: Iterable[list[str]]) -> dict[int, list[tuple[float, float, float, float]]]:
    rows = iter(reader)
    header = next(rows, None)
    if header is None or tuple(h.strip() for h in header) != AUTHOR_COLUMNS:
        raise ProblemError(f"{path}: expected header {','.join(AUTHOR_COLUMNS)}, got {header!r}")
    table: dict[int, list[tuple[float, float, float, float]]] = {}
    for lineno, row in enumerate(rows, start=2):
        if not row:
            continue
        if len(row) != 6:
            raise ProblemError(f"{path}: line {lineno}: expected 6 fields, got {len(row)}")
        try:
            exp = int(row[0])
            vals = tuple(float(v) for v in row[2:])
        except ValueError:
            raise ProblemError(f"{path}: line {lineno}: not a number in {row!r}") from None
        if not all(math.isfinite(v) for v in vals):
            raise ProblemError(f"{path}: line {lineno}: coordinate not finite in {row!r}")
        table.setdefault(exp, []).append(vals)  # type: ignore[arg-type]
    if not table:
        raise ProblemError(f"{path}: no rows")
    return table
