"""Local search kernels on the alternating node sequence of a tour.

A tour is kept as the node sequence `start, item, placeholder, item, ...,
placeholder, end`: items sit at odd positions and placeholders at even ones.
Every edge joins the item side and the placeholder side, so reversing an
odd-length segment (2-opt) or moving an even-length segment (Or-opt) keeps the
alternation. Both turn carries into empty moves and back, which is exact when
every item fits every placeholder and is checked type by type otherwise.
Sections are kept by confining each move to the positions of one section
block (the items of a section always fill the same positions). Spare
placeholders enter by a swap move.

The kernels are plain loops over numpy arrays, compiled ahead of time with
Cython when the package is installed (their C types are in `localsearch.pxd`)
and run as ordinary Python otherwise (same results, much slower).
Random numbers come from a small explicit generator (Park-Miller), so a run
depends only on its seed.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from arrange.problem import Problem
from arrange.solver.compiled import note
from arrange.solver.linalg import linear_assignment
from arrange.solver.types import Move, Tour
from arrange.solver.unique import sorted_unique

try:
    import cython
except ImportError:  # no Cython at run time: the plain-Python kernels
    cython = SimpleNamespace(compiled=False)  # type: ignore[assignment]

if cython.compiled:
    from cython.cimports.libc.math import INFINITY, sqrt
else:
    from math import sqrt

    INFINITY = math.inf

COMPILED: bool = bool(cython.compiled)

EPS = 1e-10  # an improvement must beat this (absolute, in length units)
RNG_MOD = 2147483647  # Park-Miller "minimal standard" generator
RNG_MUL = 48271

# indices into the int64 status vector `st`
QLEN = 0  # queue length
SINGLE = 1  # 1 when every item fits every placeholder
SPARE = 2  # 1 when some type has spare placeholders
RNG = 3  # generator state
N_2OPT = 4
N_OROPT = 5
N_SPARE = 6
N_PAIRREV = 7
N_PSWAP = 8
STALL = 9  # rounds since the current tour last got shorter
PAIRREV = 10  # 1: try reversals of runs of whole pairs
ST_SIZE = 11


def rand_below(st: np.ndarray, k: int) -> int:
    """A pseudo-random integer in 0..k-1 from the generator state st[RNG]."""
    st[RNG] = (st[RNG] * RNG_MUL) % RNG_MOD
    return st[RNG] % k


def dist(X: np.ndarray, a: int, b: int) -> float:
    dx = X[a, 0] - X[b, 0]
    dy = X[a, 1] - X[b, 1]
    dz = X[a, 2] - X[b, 2]
    return sqrt(dx * dx + dy * dy + dz * dz)


def seq_cost(X: np.ndarray, seq: np.ndarray) -> float:
    c = 0.0
    for x in range(seq.shape[0] - 1):
        c += dist(X, seq[x], seq[x + 1])
    return c


def push(v: int, queue: np.ndarray, inq: np.ndarray, st: np.ndarray) -> None:
    if not inq[v]:
        inq[v] = True
        queue[st[QLEN]] = v
        st[QLEN] += 1


def push_nodes(nodes: np.ndarray, queue: np.ndarray, inq: np.ndarray, st: np.ndarray) -> None:
    """`push` every node of `nodes`, in order (the entry point from Python)."""
    for k in range(nodes.shape[0]):
        push(nodes[k], queue, inq, st)


def _reverse_ok(seq: np.ndarray, tid: np.ndarray, lo: int, hi: int) -> bool:
    """After reversing positions lo..hi, does every carry touching the segment join equal types?"""
    x = lo - 1 if (lo - 1) % 2 == 1 else lo
    while x <= hi:  # x odd: an item position, carried to x + 1
        a = seq[lo + hi - x] if lo <= x <= hi else seq[x]
        y = x + 1
        b = seq[lo + hi - y] if lo <= y <= hi else seq[y]
        if tid[a] != tid[b]:
            return False
        x += 2
    return True


def _reverse(seq: np.ndarray, pos: np.ndarray, lo: int, hi: int) -> None:
    i, j = lo, hi
    while i < j:
        t = seq[i]
        seq[i] = seq[j]
        seq[j] = t
        i += 1
        j -= 1
    for x in range(lo, hi + 1):
        pos[seq[x]] = x


def two_opt(a, seq, pos, X, nb, nbd, tid, blk, st, fc, queue, inq) -> bool:  # type: ignore[no-untyped-def]
    """Apply the first improving 2-opt move that adds an edge from `a` to one of its candidates."""
    last = seq.shape[0] - 1
    i = pos[a]
    K = nb.shape[1]
    for dirn in range(2):
        if dirn == 0:
            if i == last:
                continue
            b = seq[i + 1]
        else:
            if i == 0:
                continue
            b = seq[i - 1]
        dab = dist(X, a, b)
        for t in range(K):
            c = nb[a, t]
            if c < 0:
                break
            dac = nbd[a, t]
            if dac >= dab:
                break
            j = pos[c]
            if j < 0:
                continue
            if dirn == 0:
                if j == last:
                    continue
                d = seq[j + 1]
                if i < j:
                    lo, hi = i + 1, j
                else:
                    lo, hi = j + 1, i
            else:
                if j == 0:
                    continue
                d = seq[j - 1]
                if i < j:
                    lo, hi = i, j - 1
                else:
                    lo, hi = j, i - 1
            if lo >= hi or (hi - lo) % 2 == 1 or blk[lo] != blk[hi]:
                continue
            delta = dac + dist(X, b, d) - dab - dist(X, c, d)
            if delta < -EPS:
                if st[SINGLE] == 0 and not _reverse_ok(seq, tid, lo, hi):
                    continue
                _reverse(seq, pos, lo, hi)
                fc[0] += delta
                st[N_2OPT] += 1
                push(a, queue, inq, st)
                push(b, queue, inq, st)
                push(c, queue, inq, st)
                push(d, queue, inq, st)
                return True
    return False


def or_opt(a, max_half, seq, pos, X, nb, nbd, tid, blk, blo, bhi, st, fc, queue, inq, buf) -> bool:  # type: ignore[no-untyped-def]
    """Apply the first improving move of an even segment (1..max_half pairs' worth) that starts or ends at `a`."""
    last = seq.shape[0] - 1
    K = nb.shape[1]
    single = st[SINGLE] == 1
    i = pos[a]
    if i <= 0 or i >= last:
        return False
    for half in range(1, max_half + 1):
        L = 2 * half
        for first_side in range(2):
            lo = i if first_side == 0 else i - L + 1
            hi = lo + L - 1
            if lo < 1 or hi > last - 1 or blk[lo] != blk[hi]:
                continue
            p, q, f, e = seq[lo - 1], seq[hi + 1], seq[lo], seq[hi]
            d_pf = dist(X, p, f)
            d_eq = dist(X, e, q)
            gain = d_pf + d_eq - dist(X, p, q)
            if gain <= EPS:
                continue
            if not single and (lo - 1) % 2 == 1 and tid[p] != tid[q]:
                continue  # the join p -> q would be a carry between mismatched types
            bl, bh = blo[lo], bhi[lo]
            for side in range(2):
                end_node = f if side == 0 else e
                other = e if side == 0 else f
                limit = d_pf if side == 0 else d_eq  # gain criterion: the new edge at this end is shorter
                for t in range(K):
                    c = nb[end_node, t]
                    if c < 0:
                        break
                    dce = nbd[end_node, t]
                    if dce >= limit:
                        break
                    j = pos[c]
                    if j < 0:
                        continue
                    for c_is_u in range(2):
                        g = j if c_is_u == 1 else j - 1  # insert into the gap (seq[g], seq[g + 1])
                        if g < 0 or g + 1 > last or (lo - 1 <= g <= hi) or g < bl - 1 or g > bh:
                            continue
                        x_end = end_node if c_is_u == 1 else other  # the end placed next to u
                        forward = x_end == f
                        if forward != ((g - lo + 1) % 2 == 0):
                            continue  # parity: a forward segment needs g = lo - 1 (mod 2)
                        u, v = seq[g], seq[g + 1]
                        y_end = other if c_is_u == 1 else end_node
                        if c_is_u == 1:
                            delta = dce + dist(X, y_end, v) - dist(X, u, v) - gain
                        else:
                            delta = dist(X, u, x_end) + dce - dist(X, u, v) - gain
                        if delta >= -EPS:
                            continue
                        for s in range(L):
                            buf[s] = seq[lo + s] if forward else seq[hi - s]
                        if not single:
                            u_item = g % 2 == 1
                            if u_item and (tid[u] != tid[buf[0]] or tid[buf[L - 1]] != tid[v]):
                                continue
                            if not forward:
                                ok = True
                                s = 1 if u_item else 0  # carries inside the placed segment
                                while s < L - 1:
                                    if tid[buf[s]] != tid[buf[s + 1]]:
                                        ok = False
                                        break
                                    s += 2
                                if not ok:
                                    continue
                        if g > hi:
                            for x in range(hi + 1, g + 1):
                                seq[x - L] = seq[x]
                            for s in range(L):
                                seq[g - L + 1 + s] = buf[s]
                            for x in range(lo, g + 1):
                                pos[seq[x]] = x
                        else:
                            for x in range(lo - 1, g, -1):
                                seq[x + L] = seq[x]
                            for s in range(L):
                                seq[g + 1 + s] = buf[s]
                            for x in range(g + 1, hi + 1):
                                pos[seq[x]] = x
                        fc[0] += delta
                        st[N_OROPT] += 1
                        push(p, queue, inq, st)
                        push(q, queue, inq, st)
                        push(f, queue, inq, st)
                        push(e, queue, inq, st)
                        push(u, queue, inq, st)
                        push(v, queue, inq, st)
                        return True
    return False


def _pair_rev_delta(X, seq, x, y) -> float:  # type: ignore[no-untyped-def]
    """Length change of reversing the order of pairs x..y (each item keeps its placeholder)."""
    before, after = seq[2 * x - 2], seq[2 * y + 1]
    delta = dist(X, before, seq[2 * y - 1]) + dist(X, seq[2 * x], after)
    delta -= dist(X, before, seq[2 * x - 1]) + dist(X, seq[2 * y], after)
    for k in range(x, y):
        delta += dist(X, seq[2 * k + 2], seq[2 * k - 1]) - dist(X, seq[2 * k], seq[2 * k + 1])
    return delta


def _pair_rev(seq, pos, x, y) -> None:  # type: ignore[no-untyped-def]
    i, j = x, y
    while i < j:
        for o in range(2):
            t = seq[2 * i - 1 + o]
            seq[2 * i - 1 + o] = seq[2 * j - 1 + o]
            seq[2 * j - 1 + o] = t
        i += 1
        j -= 1
    for z in range(2 * x - 1, 2 * y + 1):
        pos[seq[z]] = z


def pair_reverse(a, seq, pos, X, nb, nbd, pblk, st, fc, queue, inq) -> bool:  # type: ignore[no-untyped-def]
    """Apply the first improving reversal of a run of whole pairs that adds an empty move at `a`.

    Unlike 2-opt it keeps every carry, so it is always allowed by the types.
    """
    last = seq.shape[0] - 1
    K = nb.shape[1]
    ia = pos[a]
    if ia < 0:
        return False
    a_place = ia % 2 == 0  # placeholder side (placeholders and start sit at even positions)
    for t in range(K):
        c = nb[a, t]
        if c < 0:
            break
        ic = pos[c]
        if ic < 0:
            continue
        iP, iI = (ia, ic) if a_place else (ic, ia)
        if iP > iI:
            continue
        dPI = nbd[a, t]
        for case in range(2):
            if case == 0:  # P stays before the run, I becomes its first item
                if iI == last:
                    continue
                x, y = iP // 2 + 1, (iI + 1) // 2
                if dPI >= dist(X, seq[iP], seq[iP + 1]):
                    continue
            else:  # P is the run's first placeholder, I follows the run
                if iP == 0:
                    continue
                x, y = iP // 2, (iI - 1) // 2
                if dPI >= dist(X, seq[iP], seq[iP + 1]):
                    continue
            if y <= x or pblk[x] != pblk[y]:
                continue
            delta = _pair_rev_delta(X, seq, x, y)
            if delta < -EPS:
                _pair_rev(seq, pos, x, y)
                fc[0] += delta
                st[N_PAIRREV] += 1
                push(seq[2 * x - 2], queue, inq, st)
                push(seq[2 * x - 1], queue, inq, st)
                push(seq[2 * y], queue, inq, st)
                push(seq[2 * y + 1], queue, inq, st)
                return True
    return False


def place_swap(a, seq, pos, X, cnb, st, fc, queue, inq) -> bool:  # type: ignore[no-untyped-def]
    """Give the item before placeholder `a` a nearby same-type placeholder instead: a free one
    (spare) takes `a`'s place, a used one trades places with `a`."""
    last = seq.shape[0] - 1
    i = pos[a]
    if i <= 0 or i % 2 == 1 or i >= last:
        return False
    b, c = seq[i - 1], seq[i + 1]
    d_ba, d_ac = dist(X, b, a), dist(X, a, c)
    best, best_q = -EPS, -1
    for t in range(cnb.shape[1]):
        q = cnb[b, t]
        if q < 0:
            break
        j = pos[q]
        if q == a:
            continue
        if j < 0:
            d = dist(X, b, q) + dist(X, q, c) - d_ba - d_ac
        else:
            b2, c2 = seq[j - 1], seq[j + 1]  # also right when q is a's neighbour pair
            d = dist(X, b, q) + dist(X, q, c) + dist(X, b2, a) + dist(X, a, c2)
            d -= d_ba + d_ac + dist(X, b2, q) + dist(X, q, c2)
        if d < best:
            best, best_q = d, q
    if best_q < 0:
        return False
    j = pos[best_q]
    seq[i] = best_q
    pos[best_q] = i
    if j < 0:
        pos[a] = -1
        st[N_SPARE] += 1
    else:
        seq[j] = a
        pos[a] = j
        st[N_PSWAP] += 1
        push(seq[j - 1], queue, inq, st)
        push(seq[j + 1], queue, inq, st)
        push(a, queue, inq, st)
    fc[0] += best
    push(b, queue, inq, st)
    push(c, queue, inq, st)
    push(best_q, queue, inq, st)
    return True


def descend(max_steps, max_half, seq, pos, X, nb, nbd, cnb, tid, blk, blo, bhi, pblk,  # type: ignore[no-untyped-def]
            st, fc, queue, inq, buf) -> int:
    """Handle queued nodes until no candidate move improves or `max_steps` nodes were handled."""
    steps = 0
    while st[QLEN] > 0 and steps < max_steps:
        steps += 1
        st[QLEN] -= 1
        a = queue[st[QLEN]]
        inq[a] = False
        if pos[a] < 0:
            continue
        improved = two_opt(a, seq, pos, X, nb, nbd, tid, blk, st, fc, queue, inq)
        if not improved:
            improved = or_opt(a, max_half, seq, pos, X, nb, nbd, tid, blk, blo, bhi, st, fc, queue, inq, buf)
        if not improved and st[PAIRREV] == 1:
            improved = pair_reverse(a, seq, pos, X, nb, nbd, pblk, st, fc, queue, inq)
        if not improved:
            improved = place_swap(a, seq, pos, X, cnb, st, fc, queue, inq)
        if improved:
            push(a, queue, inq, st)
    return steps


def double_bridge(max_pairs, seq, pos, X, pblk, bfirst, blast, st, fc, queue, inq, buf) -> bool:  # type: ignore[no-untyped-def]
    """Swap two adjacent random runs of whole pairs inside one section block (A B C D -> A C B D)."""
    n = pblk.shape[0] - 1
    blk_id = -1
    for _ in range(64):
        x0 = 1 + rand_below(st, n)
        b = pblk[x0]
        if blast[b] - bfirst[b] >= 1:
            blk_id = b
            break
    if blk_id < 0:
        return False
    first, lastp = bfirst[blk_id], blast[blk_id]
    size = lastp - first + 1
    lb = 1 + rand_below(st, min(max_pairs, size - 1))
    lc = 1 + rand_below(st, min(max_pairs, size - lb))
    x = first + rand_below(st, size - lb - lc + 1)
    b0 = 2 * x - 1
    c0 = 2 * (x + lb) - 1
    c1 = 2 * (x + lb + lc) - 2
    a_end, b_start, b_end = seq[b0 - 1], seq[b0], seq[c0 - 1]
    c_start, c_end, d_start = seq[c0], seq[c1], seq[c1 + 1]
    delta = (
        dist(X, a_end, c_start) + dist(X, c_end, b_start) + dist(X, b_end, d_start)
        - dist(X, a_end, b_start) - dist(X, b_end, c_start) - dist(X, c_end, d_start)
    )
    nb_len = c0 - b0
    for s in range(nb_len):
        buf[s] = seq[b0 + s]
    for x2 in range(c0, c1 + 1):
        seq[x2 - nb_len] = seq[x2]
    for s in range(nb_len):
        seq[c1 - nb_len + 1 + s] = buf[s]
    for x2 in range(b0, c1 + 1):
        pos[seq[x2]] = x2
    fc[0] += delta
    push(a_end, queue, inq, st)
    push(b_start, queue, inq, st)
    push(b_end, queue, inq, st)
    push(c_start, queue, inq, st)
    push(c_end, queue, inq, st)
    push(d_start, queue, inq, st)
    return True


def _around(X, seq, z) -> float:  # type: ignore[no-untyped-def]
    """Length of the two edges at position z."""
    return dist(X, seq[z - 1], seq[z]) + dist(X, seq[z], seq[z + 1])


def place_kick(seq, pos, X, tid, tplace, tstart, st, fc, queue, inq) -> bool:  # type: ignore[no-untyped-def]
    """Give a random item a random other placeholder of its type (swapping with its user, if any)."""
    n = (seq.shape[0] - 2) // 2
    x = 1 + rand_below(st, n)
    i = 2 * x
    a = seq[i]
    t = tid[a]
    k = tstart[t + 1] - tstart[t]
    if k < 2:
        return False
    q = tplace[tstart[t] + rand_below(st, k)]
    if q == a:
        return False
    j = pos[q]
    if j < 0:
        old = _around(X, seq, i)
        seq[i] = q
        pos[q] = i
        pos[a] = -1
        fc[0] += _around(X, seq, i) - old
    else:
        old = _around(X, seq, i) + _around(X, seq, j)
        seq[i], seq[j] = q, a
        pos[q], pos[a] = i, j
        new = _around(X, seq, i) + _around(X, seq, j)
        fc[0] += new - old
        push(seq[j - 1], queue, inq, st)
        push(seq[j + 1], queue, inq, st)
        push(a, queue, inq, st)
    push(seq[i - 1], queue, inq, st)
    push(seq[i + 1], queue, inq, st)
    push(q, queue, inq, st)
    return True


def _restore(seq, pos, saved) -> None:  # type: ignore[no-untyped-def]
    for x in range(seq.shape[0]):
        pos[seq[x]] = -1
    for x in range(seq.shape[0]):
        seq[x] = saved[x]
        pos[saved[x]] = x


def ils(rounds, max_pairs, max_half, place_share, can_bridge, accept_ppm, patience, max_strength,  # type: ignore[no-untyped-def]
        seq, pos, X, nb, nbd, cnb, tid, blk, blo, bhi, pblk, bfirst, blast, tplace, tstart,
        st, fc, queue, inq, buf, cur, best) -> int:
    """Run `rounds` perturb-descend rounds; accept a round when it is not longer; keep the best in `best`/fc[1].

    A round's kick re-chooses one placeholder with probability `place_share` (in 1/1000), else it is a
    double bridge (always a re-choice when `can_bridge` is 0: no section block has two pairs). A round
    is kept when it is not longer than before it, or within `accept_ppm` (parts per million) of the best.
    After every `patience` rounds without a shorter tour the kick gets one more random step, up to
    `max_strength` steps. Returns the number of rounds done.
    """
    max_steps = 50 * seq.shape[0]
    for _r in range(rounds):
        cur[:] = seq
        cur_cost = fc[0]
        strength = 1 + min(max_strength - 1, st[STALL] // patience)
        kicks = 0
        for _ in range(strength):
            for _attempt in range(4):
                if place_share > 0 and (can_bridge == 0 or rand_below(st, 1000) < place_share):
                    ok = place_kick(seq, pos, X, tid, tplace, tstart, st, fc, queue, inq)
                else:
                    ok = double_bridge(max_pairs, seq, pos, X, pblk, bfirst, blast, st, fc, queue, inq, buf)
                if ok:
                    kicks += 1
                    break
        if kicks == 0:
            continue  # every attempt drew a no-op; the round changes nothing
        descend(max_steps, max_half, seq, pos, X, nb, nbd, cnb, tid, blk, blo, bhi, pblk, st, fc, queue, inq, buf)
        while st[QLEN] > 0:  # step cap hit: drop the rest of the queue
            st[QLEN] -= 1
            inq[queue[st[QLEN]]] = False
        if fc[0] < cur_cost - EPS:
            st[STALL] = 0
        else:
            st[STALL] += 1
        if fc[0] <= cur_cost + EPS or fc[0] <= fc[1] * (1.0 + accept_ppm * 1e-6):
            if fc[0] < fc[1] - EPS:
                best[:] = seq
                fc[1] = fc[0]
        else:
            _restore(seq, pos, cur)
            fc[0] = cur_cost
    return rounds


_M32 = 0xFFFFFFFF


def seed_word(seed: int) -> int:
    """The first 64-bit word `numpy.random.SeedSequence(seed).generate_state(1, numpy.uint64)` gives, computed
    here so that a solve need not load numpy.random (a noticeable share of a short run's start): the same
    hashing of the seed's 32-bit words into a pool of four (M. E. O'Neill's seed_seq_fe design, with numpy's
    constants), then two words drawn from the pool."""
    if seed < 0:
        raise ValueError(f"seed: expected a non-negative integer, got {seed!r}")
    words = []
    x = int(seed)
    while True:
        words.append(x & _M32)
        x >>= 32
        if x == 0:
            break
    mult = [0x43B0D7E5]

    def hashmix(value: int) -> int:
        value = (value ^ mult[0]) & _M32
        mult[0] = (mult[0] * 0x931E8875) & _M32
        value = (value * mult[0]) & _M32
        return value ^ (value >> 16)

    def mix(x: int, y: int) -> int:
        r = (0xCA01F9DD * x - 0x4973F715 * y) & _M32
        return r ^ (r >> 16)

    pool = [hashmix(words[i] if i < len(words) else 0) for i in range(4)]
    for i_src in range(4):
        for i_dst in range(4):
            if i_src != i_dst:
                pool[i_dst] = mix(pool[i_dst], hashmix(pool[i_src]))
    for w in words[4:]:
        for i_dst in range(4):
            pool[i_dst] = mix(pool[i_dst], hashmix(w))
    out = []
    h = 0x8B51F9DD
    for k in range(2):
        v = (pool[k] ^ h) & _M32
        h = (h * 0x58F38DED) & _M32
        v = (v * h) & _M32
        out.append(v ^ (v >> 16))
    return out[0] | (out[1] << 32)


def greedy_single(d_start: np.ndarray, dip: np.ndarray, items: np.ndarray, places: np.ndarray) -> None:
    """Greedy's rule on the distance arrays (one type, one section): the nearest unmoved item from where
    the arm is, then its nearest free placeholder; ties go to the lowest index, as `np.argmin` breaks them."""
    n, m = dip.shape[0], dip.shape[1]
    moved = np.zeros(n, dtype=np.bool_)
    used = np.zeros(m, dtype=np.bool_)
    _greedy_fill(d_start, dip, items, places, moved, used)


def _greedy_fill(d_start, dip, items, places, moved, used) -> None:  # type: ignore[no-untyped-def]
    n, m = dip.shape[0], dip.shape[1]
    p = -1
    for k in range(n):
        best, bi = INFINITY, 0
        for i in range(n):
            if not moved[i]:
                d = d_start[i] if p < 0 else dip[i, p]
                if d < best:
                    best, bi = d, i
        best, bp = INFINITY, 0
        for q in range(m):
            if not used[q] and dip[bi, q] < best:
                best, bp = dip[bi, q], q
        moved[bi] = True
        used[bp] = True
        items[k], places[k] = bi, bp
        p = bp


class Engine:
    """Search state of one problem: the node sequence and the arrays the kernels read.

    Node ids: items 0..n-1, placeholders n..n+m-1, start n+m, end n+m+1.
    """

    def __init__(self, problem: Problem, k: int, seed: int, pair_reverse: bool = True) -> None:
        n, m = problem.n_items, problem.n_placeholders
        self.problem = problem
        self.n, self.m = n, m
        self.S, self.E = n + m, n + m + 1
        N = n + m + 2
        X = np.zeros((N, 3))
        d = problem.dim
        X[:n, :d] = problem.item_xy
        X[n : n + m, :d] = problem.place_xy
        X[n + m, :d] = problem.start
        X[n + m + 1, :d] = problem.end
        self.X = X
        names = sorted({it.type for it in problem.items} | {p.type for p in problem.placeholders})
        tix = {t: j for j, t in enumerate(names)}
        tid = [tix[it.type] for it in problem.items] + [tix[p.type] for p in problem.placeholders] + [-1, -2]
        self.tid = np.array(tid, dtype=np.int64)
        cnt_i = np.bincount(self.tid[:n], minlength=len(names))
        cnt_p = np.bincount(self.tid[n : n + m], minlength=len(names))
        self.st = np.zeros(ST_SIZE, dtype=np.int64)
        self.st[SINGLE] = int(len(names) == 1)
        self.st[SPARE] = int(bool((cnt_p > cnt_i).any()))
        self.st[PAIRREV] = int(pair_reverse)
        self.st[RNG] = 1 + seed_word(seed) % (RNG_MOD - 1)
        self.fc = np.zeros(2)  # current cost, best cost
        ptid = self.tid[n : n + m]
        self.tplace = (np.argsort(ptid, kind="stable") + n).astype(np.int64)  # placeholder nodes grouped by type
        self.tstart = np.searchsorted(ptid[self.tplace - n], np.arange(len(names) + 1)).astype(np.int64)
        # placeholders can be re-chosen beyond 2-opt's reach: several types, spares, or sections
        self.assignment_free = len(names) > 1 or m > n or len(problem.sections) > 1
        self._blocks(problem)
        self._neighbours(problem, k)
        self.seq = np.zeros(2 * n + 2, dtype=np.int64)
        self.pos = np.full(N, -1, dtype=np.int64)
        self.queue = np.zeros(N, dtype=np.int64)
        self.inq = np.zeros(N, dtype=np.bool_)
        self.buf = np.zeros(2 * n + 2, dtype=np.int64)
        self.cur = np.zeros(2 * n + 2, dtype=np.int64)
        self.best = np.zeros(2 * n + 2, dtype=np.int64)
        self.lap_gains = 0

    def _blocks(self, problem: Problem) -> None:
        """Section blocks: the pairs a..b of a section fill positions 2a-1..2b."""
        n = self.n
        sizes = np.bincount(problem.item_section_rank).tolist()
        blk = np.full(2 * n + 2, -1, dtype=np.int64)
        blo = np.zeros(2 * n + 2, dtype=np.int64)
        bhi = np.zeros(2 * n + 2, dtype=np.int64)
        pblk = np.zeros(n + 1, dtype=np.int64)
        bfirst, blast = [], []
        first = 1
        for b, s in enumerate(sizes):
            lo, hi = 2 * first - 1, 2 * (first + s - 1)
            blk[lo : hi + 1], blo[lo : hi + 1], bhi[lo : hi + 1] = b, lo, hi
            pblk[first : first + s] = b
            bfirst.append(first)
            blast.append(first + s - 1)
            first += s
        blk[2 * n + 1] = -2
        self.blk, self.blo, self.bhi, self.pblk = blk, blo, bhi, pblk
        self.bfirst = np.array(bfirst, dtype=np.int64)
        self.blast = np.array(blast, dtype=np.int64)
        self.can_bridge = bool((self.blast > self.bfirst).any())

    def _neighbours(self, problem: Problem, k: int) -> None:
        """Candidates of every node: its k nearest of the other side plus the k//2 nearest of its type,
        in ascending distance (ties by node id)."""
        n, m = self.n, self.m
        N = n + m + 2
        dip = np.asarray(problem.d_item_place, dtype=float)
        compat = np.asarray(problem.compatible, dtype=bool)
        kc = max(1, k // 2)
        width = k + kc
        nb = np.full((N, width), -1, dtype=np.int64)
        nbd = np.full((N, width), np.inf)
        cnb = np.full((N, max(k, 1)), -1, dtype=np.int64)

        def pick(d: np.ndarray, ok: np.ndarray, rows: slice, offset: int) -> None:
            """Rows of d (distances to the other side) with same-type flags ok: fill nb, nbd and cnb."""
            order = np.argsort(d, axis=1, kind="stable")
            same = np.take_along_axis(ok, order, axis=1)
            rank = np.cumsum(same, axis=1) - 1
            near = np.arange(d.shape[1])[None, :] < k
            for mask, out, wide in (((near | (same & (rank < kc))), None, width), (same, cnb, cnb.shape[1])):
                pos = np.argsort(~mask, axis=1, kind="stable")[:, :wide]
                valid = np.take_along_axis(mask, pos, axis=1)
                node = np.take_along_axis(order, pos, axis=1)
                ids = np.where(valid, node + offset, -1)
                if out is None:
                    nb[rows, : ids.shape[1]] = ids
                    nbd[rows, : ids.shape[1]] = np.where(valid, np.take_along_axis(d, node, axis=1), np.inf)
                else:
                    out[rows, : ids.shape[1]] = ids

        pick(dip, compat, slice(0, n), n)
        pick(dip.T, compat.T, slice(n, n + m), 0)
        cnb[n:] = -1  # placeholders, start and end have no same-type placeholder candidates
        for v, d, offset in ((n + m, np.asarray(problem.d_start_item, dtype=float), 0),
                             (n + m + 1, np.asarray(problem.d_place_end, dtype=float), n)):
            near = np.argsort(d, kind="stable")[:k]
            nb[v, : len(near)] = near + offset
            nbd[v, : len(near)] = d[near]
        self.nb, self.nbd, self.cnb = nb, nbd, cnb

    def use_candidates(self, cand: np.ndarray) -> None:
        """Replace the candidate lists by `cand` (nodes x width, Engine node ids, -1 padded), e.g. the links
        of smallest LP reduced cost; each row is kept in ascending distance, as the move kernels' pruning needs."""
        N = self.n + self.m + 2
        if cand.ndim != 2 or cand.shape[0] != N:
            raise ValueError(f"candidates: expected {N} rows, got shape {cand.shape}")
        shape = (int(cand.shape[0]), int(cand.shape[1]))
        nb = np.full(shape, -1, dtype=np.int64)
        nbd = np.full(shape, np.inf)
        for v in range(N):
            row = sorted_unique(cand[v][cand[v] >= 0])
            dv = np.sqrt(((self.X[row] - self.X[v]) ** 2).sum(axis=1))
            order = np.lexsort((row, dv))
            nb[v, : len(row)] = row[order]
            nbd[v, : len(row)] = dv[order]
        self.nb, self.nbd = nb, nbd

    # --- state -------------------------------------------------------------
    def set_tour(self, tour: Tour) -> None:
        """Load a feasible tour; its cost becomes the current and the best cost."""
        n = self.n
        seq = [self.S]
        for mv in tour:
            seq += [mv.item, n + mv.placeholder]
        seq.append(self.E)
        self.seq[:] = seq
        self.pos[:] = -1
        self.pos[self.seq] = np.arange(len(seq))
        self.fc[0] = self.fc[1] = seq_cost(self.X, self.seq)
        self.best[:] = self.seq

    def tour(self, seq: np.ndarray | None = None) -> Tour:
        s = (self.seq if seq is None else seq).tolist()
        n = self.n
        return tuple(Move(s[x], s[x + 1] - n) for x in range(1, len(s) - 1, 2))

    @property
    def cost(self) -> float:
        return float(self.fc[0])

    def push_all(self) -> None:
        push_nodes(np.ascontiguousarray(self.seq[::-1]), self.queue, self.inq, self.st)

    def clear_queue(self) -> None:
        self.st[QLEN] = 0
        self.inq[:] = False

    def descend(self, max_half: int, max_steps: int | None = None) -> int:
        """Local search from the queued nodes; afterwards the best tour is updated if beaten."""
        steps = 50 * len(self.seq) if max_steps is None else max_steps
        done = descend(steps, max_half, self.seq, self.pos, self.X, self.nb, self.nbd, self.cnb, self.tid,
                       self.blk, self.blo, self.bhi, self.pblk, self.st, self.fc, self.queue, self.inq, self.buf)
        self.clear_queue()
        self._note_best()
        return int(done)

    def _note_best(self) -> None:
        if self.fc[0] < self.fc[1] - EPS:
            self.fc[1] = self.fc[0]
            self.best[:] = self.seq

    def ils(self, rounds: int, max_pairs: int, max_half: int, place_share: int, accept_ppm: float,
            patience: int, max_strength: int) -> int:
        """Perturb-descend rounds (see `ils`); placeholder kicks only where placeholders can be re-chosen."""
        share = place_share if self.assignment_free else 0
        if not self.can_bridge and share == 0:
            return 0  # nothing to perturb: every block has one pair and the placeholders are fixed
        return int(ils(rounds, max_pairs, max_half, share, int(self.can_bridge), float(accept_ppm), max(1, patience),
                       max(1, max_strength), self.seq, self.pos, self.X, self.nb, self.nbd, self.cnb,
                       self.tid, self.blk, self.blo, self.bhi, self.pblk, self.bfirst, self.blast, self.tplace,
                       self.tstart, self.st, self.fc, self.queue, self.inq, self.buf, self.cur, self.best))

    def go_best(self) -> None:
        """Make the best tour found the current one."""
        self.pos[self.seq] = -1
        self.seq[:] = self.best
        self.pos[self.seq] = np.arange(len(self.seq))
        self.fc[0] = self.fc[1]
        self.clear_queue()

    def reassign(self) -> bool:
        """Re-choose every placeholder for the current item order by a linear assignment per type.

        Position k's cost for placeholder p is d(item_k, p) + d(p, item_k+1), the last leading to `end`.
        Returns True (and queues the touched nodes) when the tour got shorter.
        """
        n, m = self.n, self.m
        seq = self.seq
        order = seq[1 : 2 * n : 2]
        nxt = np.append(order[1:], self.E)
        P = self.X[n : n + m]
        diff = self.X[nxt][:, None, :] - P[None, :, :]
        cost = self.problem.d_item_place[order] + np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
        tid = self.tid[order]
        ptid = self.tid[n : n + m]
        places = np.zeros(n, dtype=np.int64)
        for t in sorted_unique(tid).tolist():
            rows = np.flatnonzero(tid == t)
            cols = np.flatnonzero(ptid == t)
            r, c = linear_assignment(cost[np.ix_(rows, cols)])
            places[rows[r]] = cols[c]
        new = seq.copy()
        new[2 : 2 * n + 1 : 2] = places + n
        new_cost = seq_cost(self.X, new)
        if new_cost >= self.fc[0] - EPS:
            return False
        changed = np.flatnonzero(new != seq)
        self.pos[seq[changed]] = -1
        seq[changed] = new[changed]
        self.pos[seq[changed]] = changed
        self.fc[0] = new_cost
        self.lap_gains += 1
        around = np.stack([seq[changed - 1], seq[changed], seq[changed + 1]], axis=1).ravel()
        push_nodes(around, self.queue, self.inq, self.st)
        self._note_best()
        return True

    def counts(self) -> dict[str, int]:
        return {
            "moves_2opt": int(self.st[N_2OPT]),
            "moves_oropt": int(self.st[N_OROPT]),
            "moves_spare": int(self.st[N_SPARE]),
            "moves_pair_reverse": int(self.st[N_PAIRREV]),
            "moves_place_swap": int(self.st[N_PSWAP]),
            "lap_gains": self.lap_gains,
        }


note(__name__, __file__, bool(cython.compiled))
