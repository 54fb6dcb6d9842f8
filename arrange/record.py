"""What a run leaves behind: frames, video, tour plot, problem/solution/report files and a manifest.

`FrameSink` records presentation-camera frames every K simulation steps (PNG files and/or an MP4 through
imageio-ffmpeg) while a demo runs; `write_run(result, folder)` writes `problem.json` (arrange-problem/1),
`solution.json`, `report.json` (arrange-report/1), `report.md`, `manifest.json` and `tour.png`.
Files are written atomically, so a reader never sees half a file.
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from arrange.camera import CameraSpec
from arrange.problem import Item, Placeholder, Problem, dumps, write_text_atomic
from arrange.runs import LAID_DOWN, STOOD_UP, DemoResult, buffer_moves, nothing_to_move
from arrange.scenes import task_of
from arrange.scenes.rig import presentation_camera
from arrange.sim.camera import render
from arrange.sim.world import World
from arrange.solver import Move, check
from arrange.verify import round_m

REPORT_FORMAT = "arrange-report/1"
PACKAGES = ("arrange", "numpy", "scipy", "highspy", "pulp", "pybullet", "opencv-python-headless",
            "chess", "matplotlib", "imageio", "imageio-ffmpeg")
VIDEO_EVERY = 48  # simulation steps between video frames when no --frames interval is given (5 fps of sim time)


def versions() -> dict[str, str]:
    """Python and the versions of the packages a run depends on."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


class _FrameWorld(World):
    """A world that calls back every `every` simulation steps (the steps themselves are unchanged)."""

    def __init__(self, every: int, callback: Any) -> None:
        super().__init__()
        self._every = every
        self._since = 0
        self._callback = callback

    def step(self, n: int = 1) -> None:
        while n > 0:
            k = min(n, self._every - self._since)
            super().step(k)
            n -= k
            self._since += k
            if self._since >= self._every:
                self._since = 0
                self._callback(self)


class FrameSink:
    """Renders the presentation camera every `every` steps into `folder/frames/` and/or `folder/run.mp4`.

    Rendering never feeds back into the simulation, so a run with frames ends in the same state as one
    without. The time spent is booked as the "frames" stage, apart from execution.
    """

    def __init__(self, folder: Path, every: int, pngs: bool, video: bool, camera: CameraSpec | None = None,
                 max_frames: int = 5000) -> None:
        if every < 1:
            raise ValueError(f"every: expected at least 1 simulation step between frames, got {every!r}")
        self.folder = Path(folder)
        self.every, self.pngs, self.video = every, pngs, video
        self.camera = camera or presentation_camera(640, 360)
        self.max_frames = max_frames
        self.count = 0
        self._clock: Any = None
        self._writer: Any = None

    def world(self) -> World:
        return _FrameWorld(self.every, self._capture)

    def attach(self, world: World, clock: Any) -> None:
        """Start recording (after the scene is built) and book the render time on `clock`."""
        self._clock = clock
        if self.pngs:
            frames = self.folder / "frames"
            frames.mkdir(parents=True, exist_ok=True)
            for old in frames.glob("frame_*.png"):  # a rerun into the same folder starts a fresh sequence
                old.unlink()
        if self.video:
            import imageio.v2 as imageio

            fps = max(1, min(30, round(240 / self.every)))
            self._writer = imageio.get_writer(self.folder / "run.mp4", fps=fps, codec="libx264", quality=6,
                                              macro_block_size=4, ffmpeg_log_level="error")
        self._capture(world)

    def _capture(self, world: World) -> None:
        if self._clock is None or self.count >= self.max_frames:
            return
        t0 = time.perf_counter()
        rgb = render(world, self.camera).rgb
        if self.pngs:
            import imageio.v2 as imageio

            imageio.imwrite(self.folder / "frames" / f"frame_{self.count:05d}.png", rgb)
        if self._writer is not None:
            self._writer.append_data(rgb)
        self.count += 1
        self._clock.add("frames", time.perf_counter() - t0)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


# --- the main rounds joined (what problem.json / solution.json / tour.png show) ----------------------


@dataclass(frozen=True)
class CombinedTour:
    """The main rounds as one problem (all groups as sections, every slot a placeholder) and one tour.

    `cost` and `greedy_cost` are the sums over the rounds of each round's own tour (from the rest point
    back to it: the arm returns between belt stops), so the solver and greedy are compared like for like.
    """

    problem: Problem
    tour: tuple[Move, ...]
    cost: float
    greedy_tour: tuple[Move, ...]
    greedy_cost: float
    bound: float
    status: str
    seconds: float
    feasible: bool = True


def combined(result: DemoResult) -> CombinedTour | None:
    """Join the main rounds (one per belt stop) into one problem over all slots and one tour.

    When a move failed, a later belt stop may fill the same slot again: then the joined tour is not a
    feasible tour of the joined problem (`feasible` says so); the per-round tours always are.
    """
    rounds = result.main_rounds
    if not rounds:
        return None
    if any(r.problem.is_rearrangement for r in rounds):
        # a rearrangement round plans over every slot with every object where it stands: the first round's
        # problem is the run's; later belt stops plan again over the same objects, so their tours do not join
        r0 = rounds[0]
        first, greedy_tour = r0.solution.tour, r0.greedy_tour  # in the round problem's own placeholder numbers
        prob = r0.problem.with_name(f"{result.spec.name}_seed{result.config.seed}")
        return CombinedTour(prob, first, sum(r.solution.cost for r in rounds), greedy_tour,
                            sum(r.greedy_cost for r in rounds), sum(r.solution.bound for r in rounds),
                            "optimal" if all(r.solution.status == "optimal" for r in rounds) else "feasible",
                            sum(r.solution.seconds for r in rounds), len(rounds) == 1)
    spec = result.spec
    items: list[Item] = []
    tour: list[Move] = []
    greedy: list[Move] = []
    for r in rounds:
        base = len(items)
        items += list(r.problem.items)
        tour += [Move(base + m.item, r.slot_indices[m.placeholder]) for m in r.solution.tour]
        greedy += [Move(base + m.item, r.slot_indices[m.placeholder]) for m in r.greedy_tour]
    phs = tuple(Placeholder((s.pos[0], s.pos[1]), s.type) for s in spec.slots)
    prob = Problem(tuple(items), phs, spec.start, spec.end, f"{spec.name}_seed{result.config.seed}")
    statuses = {r.solution.status for r in rounds}
    status = "optimal" if statuses == {"optimal"} else "feasible"
    bounds = [r.solution.bound for r in rounds]
    bound = sum(bounds) if all(math.isfinite(b) for b in bounds) else math.nan
    return CombinedTour(prob, tuple(tour), sum(r.solution.cost for r in rounds), tuple(greedy),
                        sum(r.greedy_cost for r in rounds), bound, status, sum(r.solution.seconds for r in rounds),
                        check(prob, tuple(tour)).feasible)


def stop_reason(result: DemoResult) -> str:
    """Why the plan is not proven optimal ("" when it is): the first such round's message and gap, e.g.
    "node limit reached, gap 0.19 %" (a plan stopped by the node limit repeats; one stopped by the clock may not)."""
    for r in result.main_rounds:
        sol = r.solution
        if sol.status != "optimal":
            gap = f", gap {100.0 * sol.gap:.2f} %" if math.isfinite(sol.gap) else ""
            return f"{sol.message or sol.status}{gap}"
    return ""


# --- plots -----------------------------------------------------------------------------------------


def _type_colours(result: DemoResult) -> dict[str, tuple[float, float, float]]:
    return {t: tuple(k.color) for t, k in result.spec.kinds.items()}  # type: ignore[misc]


def _draw(ax: Any, ct: CombinedTour, tour: tuple[Any, ...], result: DemoResult, title: str) -> None:
    from matplotlib.patches import Rectangle

    spec = result.spec
    colours = _type_colours(result)
    for s in spec.slots:
        c = colours.get(s.type, (0.5, 0.5, 0.5))
        ax.add_patch(Rectangle((s.pos[1] - s.size[1] / 2, s.pos[0] - s.size[0] / 2), s.size[1], s.size[0],
                               facecolor=(*c, 0.35), edgecolor="0.4", lw=0.5))
    prob = ct.problem
    xy = np.asarray(prob.item_xy)
    for k, it in enumerate(prob.items):
        c = colours.get(it.type, (0.5, 0.5, 0.5))
        ax.scatter([xy[k, 1]], [xy[k, 0]], s=40, color=[c], edgecolors="k", linewidths=0.6, zorder=3)
    here = np.asarray(prob.start, float)
    for n, m in enumerate(tour, start=1):
        a = xy[m.item]
        b = np.asarray(prob.placeholders[m.placeholder].pos, float)
        ax.plot([here[1], a[1]], [here[0], a[0]], ls=":", color="0.55", lw=0.8, zorder=1)
        ax.annotate("", xy=(b[1], b[0]), xytext=(a[1], a[0]),
                    arrowprops={"arrowstyle": "->", "color": "tab:blue", "lw": 1.1}, zorder=2)
        ax.text(a[1], a[0] + 0.012, str(n), fontsize=6, ha="center", zorder=4)
        here = b
    end = np.asarray(prob.end, float)
    ax.plot([here[1], end[1]], [here[0], end[0]], ls=":", color="0.55", lw=0.8)
    ax.scatter([prob.start[1]], [prob.start[0]], marker="*", s=120, color="gold", edgecolors="k", zorder=4)
    ax.set_aspect("equal")
    ax.invert_xaxis()  # seen from above with the arm at the bottom: +y (left of the arm) on the left
    ax.set_xlabel("y (m)")
    ax.set_ylabel("x (m)")
    ax.set_title(title, fontsize=9)


def plot_tour(result: DemoResult, path: Path) -> bool:
    """`tour.png`: the scene from above, items, placeholders, the solver's tour and greedy's beside it."""
    ct = combined(result)
    if ct is None:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xy = np.vstack([np.asarray(ct.problem.item_xy), np.asarray(ct.problem.place_xy)])
    span_y, span_x = float(np.ptp(xy[:, 1])) + 0.1, float(np.ptp(xy[:, 0])) + 0.1
    wide = span_y > 1.3 * span_x  # panels one above the other when the scene is much wider than deep
    shape, size = ((2, 1), (10.0, 2 * 10.0 * span_x / span_y + 1.6)) if wide else ((1, 2), (12.0, 5.6))
    fig, axes = plt.subplots(*shape, figsize=size, sharex=True, sharey=True)
    method = result.config.method
    label = "optimal" if ct.status == "optimal" else ct.status
    _draw(axes[0], ct, ct.tour, result, f"{method} ({label}): {ct.cost:.3f} m")
    _draw(axes[1], ct, ct.greedy_tour, result, f"greedy: {ct.greedy_cost:.3f} m")
    fig.suptitle(f"{result.spec.name}, seed {result.config.seed}: {ct.problem.n_items} items, "
                 f"{ct.problem.n_placeholders} placeholders (carry moves as arrows, empty moves dotted)", fontsize=10)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)
    return True


# --- documents -------------------------------------------------------------------------------------


def _num(x: float, digits: int = 6) -> float | None:
    return round_m(x, digits)


def solution_doc(result: DemoResult) -> dict[str, Any] | None:
    """`solution.json`: the solver's answer (docs/format.md) for the combined tour, with greedy's cost and each
    round."""
    ct = combined(result)
    if ct is None:
        return None
    gap = 0.0 if ct.status == "optimal" else (math.inf if not math.isfinite(ct.bound) else
                                              max(0.0, (ct.cost - ct.bound) / max(ct.cost, 1e-12)))
    return {
        "status": ct.status, "cost": _num(ct.cost, 9), "bound": _num(ct.bound, 9), "gap": _num(gap, 9),
        "seconds": round(ct.seconds, 4), "method": result.config.method,
        "tour": [[m.item, m.placeholder] for m in ct.tour],
        "greedy_cost": _num(ct.greedy_cost, 9),
        "joined_tour_feasible": ct.feasible,
        "rounds": [{"round": r.round, "section": r.section, **r.solution.to_dict(),
                    "greedy_cost": _num(r.greedy_cost, 9), "placeholder_slots": list(r.slot_indices)}
                   for r in result.rounds],
    }


def report_doc(result: DemoResult) -> dict[str, Any]:
    """`report.json` in the arrange-report/1 layout (docs/format.md)."""
    spec = result.spec
    ct = combined(result)
    v = result.verdict
    index = {s.name: k for k, s in enumerate(spec.slots)}
    moves = []
    for m in result.moves:
        err = result.placement_errors.get(m.slot) if m.outcome == "placed" else None
        moves.append({"index": m.index, "round": m.round, "section": m.section, "item": m.item, "type": m.type,
                      "pick": [round(m.pick[0], 5), round(m.pick[1], 5)], "placeholder": index.get(m.slot),
                      "slot": m.slot, "outcome": m.outcome, "attempts": m.attempts,
                      "error_m": None if err is None else round(err, 5), "message": m.message,
                      "sim_seconds": round(m.sim_seconds, 4)})
    repairs = [r for r in result.rounds if r.round > 0]
    doc: dict[str, Any] = {
        "format": REPORT_FORMAT,
        "demo": result.config.demo,
        "seed": result.config.seed,
        "config": result.config.to_dict(),
        "versions": versions(),
        "target": None if v is None else v.target,
        "placeholders": [{"name": s.name, "pos": [round(c, 5) for c in s.pos], "type": s.type,
                          "size": [round(c, 5) for c in s.size]} for s in spec.slots],
        "objects": [{"type": o.type, "final_pos": [round(c, 5) for c in o.pos], "yaw": round(o.yaw, 4),
                     "upright": o.upright, "slot": o.slot} for o in result.objects],
        "final_state": None if v is None else {
            "perceived": v.perceived.state, "ground_truth": v.ground_truth.state, "correct": v.correct,
            "perceived_correct": v.perceived.correct, "ground_truth_correct": v.ground_truth.correct,
            "problems": {"perceived": list(v.perceived.problems), "ground_truth": list(v.ground_truth.problems)},
        },
        "pieces_found": result.pieces_found,
        "moves": moves,
        "moves_placed": sum(m.outcome == "placed" for m in result.moves),
        "buffer_moves": buffer_moves(result),
        "repair_rounds": len(repairs),
        "solution": None if ct is None else {
            "status": ct.status, "method": result.config.method, "cost": _num(ct.cost),
            "bound": _num(ct.bound), "greedy_cost": _num(ct.greedy_cost),
            "sections": sorted({r.section for r in result.main_rounds}),
        },
        "error": result.error,
        "stopped": result.stopped,
        "faults": [{"kind": f.kind, "moves_done": f.moves_done, "sim_time": f.sim_time, "object": f.object,
                    "type": f.type, "what": f.note, "applied": f.applied,
                    "noticed": None if f.noticed is None else {
                        "moves_done": f.noticed.moves_done, "sim_time": round(f.noticed.sim_time, 3),
                        "how": f.noticed.kind, "what": f.noticed.text},
                    "handled": f.handled} for f in result.faults],
        "notices": list(result.extras.get("notices", [])),
        "warnings": list(result.extras.get("warnings", [])),
        "timings": dict(result.timings),
    }
    if task_of(spec).by_section():
        doc["groups"] = [{"section": s, "moves": [m["index"] for m in moves if m["section"] == s]}
                         for s in spec.sections]
    return doc


def manifest_doc(result: DemoResult, argv: list[str] | None = None) -> dict[str, Any]:
    """`manifest.json`: what regenerates the run (seed, config, versions, command) and the files written."""
    return {
        "format": "arrange-manifest/1", "seed": result.config.seed, "config": result.config.to_dict(),
        "seeds": "numpy SeedSequence(seed).spawn(3): scene sampling, camera noise, solver random seed",
        "versions": versions(), "platform": f"{platform.system()} {platform.machine()}",
        "command": list(sys.argv if argv is None else argv),
        "scene": result.spec.to_dict(),
    }


def _fmt_state(state: Any) -> str:
    if isinstance(state, str):
        return f"`{state}`"
    filled = {k: t for k, t in state.items() if t is not None}
    return ", ".join(f"{k}={t}" for k, t in sorted(filled.items())) or "(empty)"


def report_md(result: DemoResult, doc: dict[str, Any], files: list[str]) -> str:
    """`report.md`: the same facts for a person, with the pictures linked."""
    c = result.config
    lines = [f"# {c.demo} demo, seed {c.seed}", ""]
    fs = doc["final_state"]
    if fs is not None:
        lines.append(f"**Final state {'correct' if fs['correct'] else 'NOT correct'}** "
                     f"(perception: {'yes' if fs['perceived_correct'] else 'no'}, "
                     f"ground truth: {'yes' if fs['ground_truth_correct'] else 'no'}).")
    if nothing_to_move(result):
        lines += ["", "Nothing to move: the first reading found every object where the target wants it."]
    elif result.error:
        lines += ["", f"Stopped early: {result.error}"]
    for w in doc.get("warnings", []):
        lines += ["", f"Went on despite: {w}"]
    lines += ["", f"- target: {_fmt_state(doc['target'])}" if doc["target"] is not None else "- target: -"]
    if fs is not None:
        lines += [f"- perceived: {_fmt_state(fs['perceived'])}", f"- ground truth: {_fmt_state(fs['ground_truth'])}"]
        for side in ("perceived", "ground_truth"):
            for p in fs["problems"][side]:
                lines.append(f"  - {side.replace('_', ' ')}: {p}")
    sol = doc["solution"]
    stood = sum(m["outcome"] == STOOD_UP for m in doc["moves"])
    laid = sum(m["outcome"] == LAID_DOWN for m in doc["moves"])
    lines += ["", f"- objects found by perception: {result.pieces_found}",
              f"- moves: {doc['moves_placed']} of {len(doc['moves']) - stood - laid} placed"
              + (f", {doc['buffer_moves']} through a buffer" if doc["buffer_moves"] else "")
              + (f", {laid} piece(s) on its head laid down" if laid else "")
              + (f", {stood} lying object(s) stood up" if stood else "") + f", {doc['repair_rounds']} repair round(s)"]
    if sol is not None:
        why = stop_reason(result)
        lines.append(f"- tour: {sol['cost']:.3f} m ({c.method}, {sol['status']}{': ' + why if why else ''}); "
                     f"greedy {sol['greedy_cost']:.3f} m")
    if doc["faults"]:
        lines += ["", "## Faults", "", "| # | kind | after move | sim time (s) | object | what | noticed | handled |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for k, f in enumerate(doc["faults"]):
            seen = "-" if f["noticed"] is None else f"after move {f['noticed']['moves_done']}: {f['noticed']['what']}"
            obj = "-" if f["object"] < 0 else f"{f['object']} ({f['type']})"
            lines.append(f"| {k} | {f['kind']} | {f['moves_done']} | {f['sim_time']:.1f} | {obj} | {f['what']} | "
                         f"{seen} | {f['handled']} |")
    t = doc["timings"]
    lines += ["", "| stage | seconds |", "| --- | --- |"] + [f"| {k} | {v:.2f} |" for k, v in t.items()]
    if "tour.png" in files:
        lines += ["", "![tour](tour.png)"]
    if "run.mp4" in files:
        lines += ["", "[video](run.mp4)"]
    if "frames" in files:
        lines += ["", f"{result.frames} frames in [frames/](frames/)"]
    lines += ["", "## Moves", "", "| # | round | group | type | slot | outcome | attempts | error (mm) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for m in doc["moves"]:
        e = "-" if m["error_m"] is None else f"{1000 * m['error_m']:.1f}"
        lines.append(f"| {m['index']} | {m['round']} | {m['section']} | {m['type']} | {m['slot']} | {m['outcome']} | "
                     f"{m['attempts']} | {e} |")
    lines += ["", "Files: " + ", ".join(f"[{f}]({f})" for f in files), ""]
    return "\n".join(lines)


def write_run(result: DemoResult, folder: Path, argv: list[str] | None = None) -> dict[str, Any]:
    """Write every output of a run into `folder` (which exists); returns the report document."""
    folder = Path(folder)
    files: list[str] = []
    ct = combined(result)
    if ct is not None:
        write_text_atomic(folder / "problem.json", dumps(ct.problem))
        files.append("problem.json")
        sol = solution_doc(result)
        write_text_atomic(folder / "solution.json", json.dumps(sol, indent=1) + "\n")
        files.append("solution.json")
        if plot_tour(result, folder / "tour.png"):
            files.append("tour.png")
    doc = report_doc(result)
    write_text_atomic(folder / "report.json", json.dumps(doc, indent=1) + "\n")
    files.append("report.json")
    write_text_atomic(folder / "manifest.json", json.dumps(manifest_doc(result, argv), indent=1) + "\n")
    files.append("manifest.json")
    if (folder / "run.mp4").exists():
        files.append("run.mp4")
    if (folder / "frames").is_dir():
        files.append("frames")
    write_text_atomic(folder / "report.md", report_md(result, doc, files + ["report.md"]))
    return doc


def strip_timings(doc: dict[str, Any]) -> dict[str, Any]:
    """A report without its wall-clock figures (what two runs with one seed must share)."""
    out = dict(doc)
    out.pop("timings", None)
    return json.loads(json.dumps(out))


__all__ = ["CombinedTour", "FrameSink", "combined", "manifest_doc", "plot_tour", "report_doc", "report_md",
           "solution_doc", "strip_timings", "versions", "write_run"]
