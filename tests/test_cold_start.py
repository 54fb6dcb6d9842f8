"""A quick start: the kernels come compiled from the install, and `arrange solve` loads only what it needs."""

from __future__ import annotations

import json
import shlex
import shutil
import subprocess
import sys
import sysconfig

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from arrange.datasets import author_csv, path
from arrange.solver import flows, linalg, localsearch, movegains
from arrange.solver.unique import sorted_unique

# packages a solve must not load: numba is gone, scipy is for the shaking method only, pulp for --method pulp,
# and the simulation, perception and video stacks belong to the demos
HEAVY = ("numba", "scipy", "pulp", "chess", "pybullet", "cv2", "matplotlib", "trimesh", "imageio")


def loaded_by(*argv: str) -> dict[str, bool]:
    """Run `arrange *argv` in a fresh interpreter; which of HEAVY (and numpy, highspy) it imported."""
    names = (*HEAVY, "numpy", "highspy", "numpy.random", "numpy.ma")
    code = ("import json, sys\n"
            "from arrange.cli import main\n"
            "try:\n"
            f"    main({list(argv)!r})\n"
            "except SystemExit:\n"
            "    pass\n"
            f"print(json.dumps({{m: m in sys.modules for m in {names!r}}}), file=sys.stderr)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stderr.strip().splitlines()[-1])


def test_kernels_are_compiled_by_the_install() -> None:
    """Where a C compiler exists, the install built the kernels: the modules are the compiled ones."""
    cc = shlex.split(sysconfig.get_config_var("CC") or "cc")[0]
    if shutil.which(cc) is None:
        pytest.skip(f"no C compiler ({cc}): the kernels run as plain Python here")
    for mod in (localsearch, flows, linalg, movegains):
        assert not mod.__file__.endswith(".py"), f"{mod.__name__} runs from its source: rebuild with pip install -e ."
    assert localsearch.COMPILED


@pytest.mark.parametrize("argv", [
    ["solve", str(path("timeframe46", "tf46_01.json")), "--json"],
    ["solve", str(path("typed", "chess", "chess_01.json")), "--json"],
    ["solve", str(author_csv("100")), "--experiment", "1000", "--json"],
    ["solve", str(path("typed", "packing", "packing_01.json")), "--method", "heuristic", "--json"],
    ["solve", str(path("typed", "tiny", "tiny_01.json")), "--method", "greedy", "--json"],
    ["solve", str(path("rearrange", "tiny", "rearrange_11_08.json")), "--json"],
    ["solve", str(path("rearrange", "chess", "legal_1750_reset.json")), "--json"],
    ["solve", str(path("rearrange", "tiny", "rearrange_11_13.json")), "--method", "greedy", "--json"],
], ids=["time-frame", "chess", "100-pairs", "heuristic", "greedy", "rearrangement", "board-reset",
        "rearrangement-greedy"])
def test_solve_loads_only_what_it_needs(argv: list[str]) -> None:
    """`arrange solve` loads numpy (and HiGHS for mip and heuristic), never numba, scipy, pulp, numpy.random,
    numpy.ma or the demos' packages; a rearrangement's local search draws its kicks from numpy.random."""
    got = loaded_by(*argv)
    assert got["numpy"]
    assert got["highspy"] == ("greedy" not in argv)
    rearranging = "rearrange" in argv[1] and "greedy" not in argv
    assert [m for m in (*HEAVY, "numpy.ma", *(() if rearranging else ("numpy.random",))) if got[m]] == []


@pytest.mark.parametrize("seed", range(40))
def test_sorted_unique_is_np_unique(seed: int) -> None:
    """The solver's own distinct-values helper gives what `np.unique` gives, on empty, single and random
    integer arrays of several shapes and dtypes."""
    rng = np.random.default_rng(seed)
    size = [0, 1, 2, 7, 100, 1000][seed % 6]
    a = rng.integers(-5 if seed % 2 else 0, 3 + seed * 7, size=size).astype([np.int64, np.int32, np.intp][seed % 3])
    if seed % 4 == 3 and size:
        a = a.reshape(size, 1) if size % 2 else a.reshape(2, -1)
    got, want = sorted_unique(a), np.unique(a)
    assert got.dtype == want.dtype and np.array_equal(got, want)


def test_chess_help_loads_nothing_heavy() -> None:
    """`arrange chess --help` loads neither the simulation stack nor numpy."""
    got = loaded_by("chess", "--help")
    assert [m for m, on in got.items() if on] == []


def test_linear_assignment_matches_scipy() -> None:
    """The own rectangular assignment picks scipy's assignment, ties included (integer costs), both orientations."""
    rng = np.random.default_rng(0)
    for k in range(400):
        nr, nc = int(rng.integers(1, 9)), int(rng.integers(1, 12))
        c = rng.integers(0, 4, (nr, nc)).astype(float) if k % 2 else rng.uniform(0, 1, (nr, nc))
        r1, c1 = linear_sum_assignment(c)
        r2, c2 = linalg.linear_assignment(c)
        assert np.array_equal(r1, r2) and np.array_equal(c1, c2)


def test_linear_assignment_refuses_bad_costs() -> None:
    """NaN costs and matrices without a finite assignment are refused with a clear error."""
    with pytest.raises(ValueError, match="NaN"):
        linalg.linear_assignment(np.array([[np.nan, 1.0]]))
    with pytest.raises(ValueError, match="no finite assignment"):
        linalg.linear_assignment(np.array([[np.inf, np.inf], [1.0, 2.0]]))


def test_seed_word_matches_numpy() -> None:
    """The local search's seed hashing equals numpy's SeedSequence for small, large and many-word seeds."""
    rng = np.random.default_rng(1)
    seeds = [0, 1, 7, 2**32 - 1, 2**32, 2**64 + 5, 2**200 + 12345, *map(int, rng.integers(0, 2**63, 200))]
    for s in seeds:
        assert localsearch.seed_word(s) == int(np.random.SeedSequence(s).generate_state(1, dtype=np.uint64)[0])
