"""Two-state kernels: Viterbi as a clamp scan in difference form, chunked lanes, forward products as a scan.

The maths is described in docs/mood.md ("Algorithms"); each kernel equals the textbook recursion.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["backtrack2", "clamp_scan", "prod_scan", "viterbi2_chunked", "viterbi2_diff_scan"]

_SCAN_BASE = 32  # scan sub-problems this small run as a plain Python loop
_clip = np._core.umath.clip  # the clip ufunc itself: np.clip's Python wrapper costs more than small calls


def clamp_scan(d0: float, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.float64]:
    """All prefixes of ``D_n = clip(D_{n-1}, lo_n, hi_n)`` from ``D_0 = d0``; returns ``D_1..D_n`` (n,).

    Requires ``lo <= hi`` elementwise. Work-efficient scan: pairs of clamps compose into one clamp
    (``clip(clip(x, l1, h1), l2, h2) = clip(x, clip(l1, l2, h2), clip(h1, l2, h2))``); the odd prefixes
    come from the half-size problem, the even ones from one more clamp. Clamps only compare, so the
    result is exact: no rounding at all.
    """
    n = lo.shape[0]
    out = np.empty(n)
    if n <= _SCAN_BASE:
        d = d0
        for k in range(n):
            d = min(max(d, float(lo[k])), float(hi[k]))
            out[k] = d
        return out
    h = n // 2
    lo2 = lo[: 2 * h].reshape(h, 2)
    hi2 = hi[: 2 * h].reshape(h, 2)
    lp = _clip(lo2[:, 0], lo2[:, 1], hi2[:, 1])
    hp = _clip(hi2[:, 0], lo2[:, 1], hi2[:, 1])
    odd = clamp_scan(d0, lp, hp)
    out2 = out[: 2 * h].reshape(h, 2)
    out2[:, 1] = odd
    out2[0, 0] = d0
    out2[1:, 0] = odd[:-1]
    _clip(out2[:, 0], lo2[:, 0], hi2[:, 0], out=out2[:, 0])
    if n > 2 * h:
        out[-1] = min(max(float(odd[-1]), float(lo[-1])), float(hi[-1]))
    return out


def _step_params(
    lo: NDArray[np.float64] | float, hi: NDArray[np.float64] | float, k: NDArray[np.float64]
) -> tuple[Any, Any, NDArray[np.float64], Any]:
    """Rewrite ``d' = max(d, lo) - max(d, hi) + k`` as ``d' = rho clip(d, a, b) + c`` with ``a <= b``.

    ``lo <= hi`` (staying is likelier than switching twice): ``rho = 1, a = lo, b = hi, c = k - hi``.
    ``lo > hi`` (switching favoured): ``rho = -1, a = hi, b = lo, c = k + lo``. Returns ``(a, b, c, flip)``
    with ``flip`` = (rho == -1), a bool (scalar) or bool array, False when no step flips.
    """
    flip = np.greater(lo, hi)
    if not np.any(flip):
        return lo, hi, np.subtract(k, hi), False
    a = np.minimum(lo, hi)
    b = np.maximum(lo, hi)
    c = np.where(flip, np.add(k, lo), np.subtract(k, hi))
    return a, b, c, flip


def _signed_clamp_prefix(d0: float, a: Any, b: Any, c: NDArray[np.float64], flip: Any) -> NDArray[np.float64]:
    """All values of ``d_n = rho_n clip(d_{n-1}, a_n, b_n) + c_n`` (``rho = -1`` where ``flip``) from ``d0``.

    Args are per step n = 1..m: arrays of length m (``a``, ``b``, ``flip`` may be scalars). Returns
    (m + 1,) with ``d[0] = d0``. A running sign and a cumulative sum reduce it to the pure clamp recursion
    of :func:`clamp_scan`: with ``sigma_n = rho_1 ... rho_n`` and ``u_n = sigma_n d_n``,
    ``u_n = clip(u_{n-1}, a', b') + sigma_n c_n`` where ``[a', b'] = sigma_{n-1} [a_n, b_n]`` (sorted).
    """
    m = c.shape[0]
    d = np.empty(m + 1)
    d[0] = d0
    if m == 0:
        return d
    if not np.any(flip):
        cum = np.cumsum(c)
        lo_s = np.empty(m)
        hi_s = np.empty(m)
        scalar = np.ndim(a) == 0
        lo_s[0] = a if scalar else a[0]
        hi_s[0] = b if scalar else b[0]
        np.subtract(a if scalar else a[1:], cum[:-1], out=lo_s[1:])
        np.subtract(b if scalar else b[1:], cum[:-1], out=hi_s[1:])
        np.add(clamp_scan(d0, lo_s, hi_s), cum, out=d[1:])
        return d
    flip_a = np.broadcast_to(flip, (m,))
    a_a = np.broadcast_to(np.asarray(a, dtype=np.float64), (m,))
    b_a = np.broadcast_to(np.asarray(b, dtype=np.float64), (m,))
    sigma = 1.0 - 2.0 * (np.cumsum(flip_a, dtype=np.int64) & 1)  # sigma_n after step n
    pos = np.empty(m, dtype=np.bool_)
    pos[0] = True
    pos[1:] = sigma[:-1] > 0
    cum = np.cumsum(sigma * c)
    prev = np.empty(m)
    prev[0] = 0.0
    prev[1:] = cum[:-1]
    lo_s = np.where(pos, a_a, -b_a) - prev
    hi_s = np.where(pos, b_a, -a_a) - prev
    d[1:] = sigma * (clamp_scan(d0, lo_s, hi_s) + cum)
    return d


def viterbi2_diff_scan(
    d0: float, lo: NDArray[np.float64] | float, hi: NDArray[np.float64] | float, k: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Every ``d_n`` (m + 1,) of the two-state max-product recursion ``d_n = max(d, lo) - max(d, hi) + k_n``.

    Per step n = 1..m: ``lo = la10 - la00``, ``hi = la11 - la01`` (arrays or scalars) and
    ``k = la00 - la01 + le_n(0) - le_n(1)`` (array), where ``d_n = delta_n(0) - delta_n(1)``.
    """
    a, b, c, flip = _step_params(lo, hi, k)
    return _signed_clamp_prefix(d0, a, b, c, flip)


def _lanes(x: Any, n_lanes: int, length: int) -> Any:
    """First ``n_lanes * length`` entries of a per-step array as (length, n_lanes): lane j holds chunk j."""
    if np.ndim(x) == 0:
        return x
    return np.ascontiguousarray(x[: n_lanes * length].reshape(n_lanes, length).T)


def viterbi2_chunked(
    d0: float,
    lo: Any,
    hi: Any,
    k: NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.intp]],
    tol: float,
    n_lanes: int,
    want_d: bool,
) -> tuple[NDArray[np.int8], NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.float64]]:
    """Two-state Viterbi over one long sequence, split into ``n_lanes`` chunks run side by side.

    The recursion runs over time with numpy vectorised across chunks (one lane per chunk), so each numpy
    call does ``n_lanes`` steps' worth of work:

    1. Each chunk's composite map ``G(x) = clip(sigma x + C, lower, upper)`` (clamp maps compose into clamp
       maps): its images of -BIG and +BIG give ``lower, upper``; ``sigma`` and ``C`` come from the steps'
       signs and shifts.
    2. The true value entering each chunk, from the chunk-level recursion ``F_c = G_c(F_{c-1})``
       (:func:`_signed_clamp_prefix` over the composites: a scan).
    3. The exact recursion from those entry values, storing ``d`` before every step; back-pointers for
       all steps at once.
    4. Back-tracking per chunk from both possible end states (two lanes), then the chunk-level
       composition of the resulting maps {0,1} -> {0,1} (:func:`backtrack2`), then the per-chunk pick.

    The steps that do not fill a whole chunk (fewer than one chunk length) run through the scan.
    Args as :func:`viterbi2_diff_scan`, plus the tie tolerance; ``k`` may also be ``(table, symbols)``
    for ``k = table[symbols]`` with constant ``lo, hi`` (gathered straight into the chunk layout). Returns
    the path (m + 1,), all ``d`` (m + 1,) if ``want_d`` (else None), ``d`` before each step of the chunks
    in chunk layout (length, n_lanes), and ``d`` over the remaining steps (from the last chunk's exit).
    """
    layout = _chunk_layout(lo, hi, k, n_lanes)
    length, main, m = layout.length, layout.main, layout.m
    # 1. Composite maps; 2. the value entering each chunk (d0, then each chunk's exit).
    exits = _chunk_entries(d0, *_composite_maps(layout))
    # 3. Exact recursion from the entry values.
    d_prev = np.empty((length, n_lanes))
    v = exits[:-1].copy()
    for i in range(length):
        d_prev[i] = v
        layout.advance(v, i)
    lo_l, hi_l = _lanes(lo, n_lanes, length), _lanes(hi, n_lanes, length)
    psi0 = d_prev < np.subtract(lo_l, tol)
    psi1 = d_prev < np.subtract(hi_l, tol)
    # Remaining steps (fewer than one chunk): plain scan from the last exit.
    tail_lo = lo if np.ndim(lo) == 0 else lo[main:]
    tail_hi = hi if np.ndim(hi) == 0 else hi[main:]
    d_tail = viterbi2_diff_scan(float(v[-1]), tail_lo, tail_hi, layout.k_tail)
    last = int(d_tail[-1] < -tol)
    x_tail = backtrack2(
        d_tail[:-1] < np.subtract(tail_lo, tol),
        d_tail[:-1] < np.subtract(tail_hi, tol),
        last,
        with_swaps=layout.flips,
    )
    # 4. Back-tracking per chunk from both end states, then which end state each chunk really has.
    x_main = _backtrack_chunks(psi0, psi1, int(x_tail[0]))
    path = np.empty(m + 1, dtype=np.int8)
    path[:main] = x_main.T.reshape(-1)
    path[main:] = x_tail
    if not want_d:
        return path, None, d_prev, d_tail
    d = np.empty(m + 1)
    d[:main] = d_prev.T.reshape(-1)
    d[main:] = d_tail
    return path, d, d_prev, d_tail


@dataclass(frozen=True)
class _ChunkLayout:
    """The chunks' steps side by side: lane j of each (length, n_lanes) array holds chunk j's steps.

    A step maps ``x -> rho * clip(x, a, b) + c``; ``a`` and ``b`` may be scalars (constant transitions),
    ``rho`` is None when no step flips. ``k_tail`` holds ``k`` of the ``m - main`` steps after the chunks.
    """

    m: int
    n_lanes: int
    length: int
    a: Any
    b: Any
    c: NDArray[np.float64]
    rho: NDArray[np.float64] | None
    flips: bool
    k_tail: NDArray[np.float64]

    def __post_init__(self) -> None:
        # Decided once: advance() runs once per step and lane row, so it keeps to plain indexing.
        object.__setattr__(self, "_a_const", np.ndim(self.a) == 0)
        object.__setattr__(self, "_b_const", np.ndim(self.b) == 0)

    @property
    def main(self) -> int:
        """Steps in whole chunks."""
        return self.n_lanes * self.length

    def advance(self, v: NDArray[np.float64], i: int) -> None:
        """Apply step ``i`` of every lane to ``v`` (n_lanes,) in place."""
        _clip(v, self.a if self._a_const else self.a[i], self.b if self._b_const else self.b[i], out=v)
        if self.rho is not None:
            v *= self.rho[i]
        v += self.c[i]


def _chunk_layout(
    lo: Any, hi: Any, k: NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.intp]], n_lanes: int
) -> _ChunkLayout:
    """The step maps of :func:`viterbi2_chunked`'s inputs, in chunk layout."""
    if isinstance(k, tuple):
        table, sym = k
        m = sym.shape[0]
    else:
        m = k.shape[0]
    length = m // n_lanes
    main = n_lanes * length
    if isinstance(k, tuple) and not np.any(np.greater(lo, hi)):
        # Constant, staying favoured: c = k - hi per symbol, gathered straight into lanes.
        c_table = table - hi
        c_l = c_table[sym[:main].reshape(n_lanes, length).T]
        return _ChunkLayout(m, n_lanes, length, lo, hi, c_l, None, False, table[sym[main:]])
    if isinstance(k, tuple):
        k = table[sym]
    a_f, b_f, c_f, flip_f = _step_params(lo, hi, k)
    flips = bool(np.any(flip_f))
    a_l, b_l = _lanes(a_f, n_lanes, length), _lanes(b_f, n_lanes, length)
    c_l = _lanes(c_f, n_lanes, length)
    rho_l = 1.0 - 2.0 * _lanes(np.broadcast_to(flip_f, (m,)), n_lanes, length) if flips else None
    return _ChunkLayout(m, n_lanes, length, a_l, b_l, c_l, rho_l, flips, k[main:])


def _composite_maps(
    layout: _ChunkLayout,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Each chunk's composite map ``G(x) = clip(sigma x + C, lower, upper)``: ``(lower, upper, sigma, C)``.

    Its images of -BIG and +BIG give ``lower, upper``; ``sigma`` and ``C`` come from the steps' signs and
    shifts.
    """
    big = 1e300
    n_lanes, c_l, rho_l = layout.n_lanes, layout.c, layout.rho
    v_lo = np.full(n_lanes, -big)
    v_hi = np.full(n_lanes, big)
    for i in range(layout.length):
        for v in (v_lo, v_hi):
            layout.advance(v, i)
    lower = np.minimum(v_lo, v_hi)
    upper = np.maximum(v_lo, v_hi)
    if rho_l is None:
        sigma = np.ones(n_lanes)
        shift = c_l.sum(axis=0)
    else:
        # Interior maps x -> rho x + c compose to x -> sigma x + C with C = sum_i (rho_{i+1} ... rho_L) c_i.
        neg = rho_l < 0
        after = np.cumsum(neg[::-1], axis=0, dtype=np.int64)[::-1] - neg  # flips strictly after step i
        shift = ((1.0 - 2.0 * (after & 1)) * c_l).sum(axis=0)
        sigma = 1.0 - 2.0 * (neg.sum(axis=0) & 1)
    return lower, upper, sigma, shift


def _chunk_entries(
    d0: float,
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    sigma: NDArray[np.float64],
    shift: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``d0`` and each chunk's exit value (n_lanes + 1,): the chunk-level recursion ``F_c = G_c(F_{c-1})``.

    ``F_c = clip(sigma F + C, lower, upper) = rho' clip(F, a', b') + C``, a scan
    (:func:`_signed_clamp_prefix`).
    """
    pos = sigma > 0
    ca = np.where(pos, lower - shift, shift - upper)
    cb = np.where(pos, upper - shift, shift - lower)
    return _signed_clamp_prefix(d0, ca, cb, shift, ~pos)


def _backtrack_chunks(psi0: NDArray[np.bool_], psi1: NDArray[np.bool_], tail_start: int) -> NDArray[np.bool_]:
    """Path over the chunks (length, n_lanes) from their back-pointers and the state the tail starts in.

    Per chunk from both possible end states (two lanes), then the chunk-level composition of the resulting
    maps {0,1} -> {0,1} (:func:`backtrack2`), then the per-chunk pick.
    """
    length, n_lanes = psi0.shape
    diff = psi0 ^ psi1
    x0 = np.empty((length, n_lanes), dtype=np.bool_)
    x1 = np.empty((length, n_lanes), dtype=np.bool_)
    cur0 = np.zeros(n_lanes, dtype=np.bool_)
    cur1 = np.ones(n_lanes, dtype=np.bool_)
    tmp = np.empty(n_lanes, dtype=np.bool_)
    for i in range(length - 1, -1, -1):
        np.logical_and(cur0, diff[i], out=tmp)
        np.logical_xor(psi0[i], tmp, out=x0[i])
        np.logical_and(cur1, diff[i], out=tmp)
        np.logical_xor(psi0[i], tmp, out=x1[i])
        cur0, cur1 = x0[i], x1[i]
    ends = backtrack2(x0[0, 1:], x1[0, 1:], tail_start, with_swaps=True)  # state after each chunk
    return x0 ^ (ends.astype(np.bool_) & (x0 ^ x1))


def backtrack2(
    psi0: NDArray[np.bool_], psi1: NDArray[np.bool_], last: int, with_swaps: bool = True
) -> NDArray[np.int8]:
    """Resolve ``x_k = psi_{k+1}(x_{k+1})`` for all k at once; returns x (len(psi0) + 1,) int8.

    ``psi0[k], psi1[k]`` are the back-pointers of step k+1 for current state 0 and 1, ``last`` the final
    state.

    Each map {0,1} -> {0,1} is constant (psi0 == psi1), the identity (0, 1) or a swap (1, 0). x_k is the
    value of the nearest constant map at or after k (or ``last``), flipped once per swap in between.
    ``with_swaps=False`` skips the swap check when no step favours switching (then no swap can occur).
    """
    m = psi0.shape[0]
    x = np.empty(m + 1, dtype=np.int8)
    x[m] = last
    if m == 0:
        return x
    const = psi0 == psi1
    cidx = np.flatnonzero(const)
    # before[k] = number of constant maps at indices < k, so the next one at or after k is cidx[before[k]].
    before = np.empty(m, dtype=np.int32 if m < 2**31 else np.int64)
    before[0] = 0
    np.cumsum(const[:-1], out=before[1:])
    cval = np.empty(cidx.shape[0] + 1, dtype=np.int8)
    cval[:-1] = psi0[cidx]
    cval[-1] = last
    np.take(cval, before, out=x[:m])
    if with_swaps:
        swap = psi0 & ~psi1
        if swap.any():
            sb = np.zeros(m + 1, dtype=np.int64)
            np.cumsum(swap, out=sb[1:])
            nxt = np.append(cidx, m)[before]
            x[:m] ^= ((sb[nxt] - sb[:m]) & 1).astype(np.int8)
    return x


def prod_scan(
    v0: float, v1: float, m00: NDArray[np.float64], m01: NDArray[np.float64], m10: NDArray[np.float64],
    m11: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """All normalised prefixes ``r_k = v M_1 ... M_k / |.|_1`` of a 2-vector times 2x2 non-negative matrices.

    Same work-efficient scan as :func:`clamp_scan` in the (+, *) semiring; each pair product is rescaled
    to unit sum (the scale does not change a normalised result). Returns ``(r0, r1)``, each (n,).
    """
    n = m00.shape[0]
    r0 = np.empty(n)
    r1 = np.empty(n)
    if n <= _SCAN_BASE:
        a, b = v0, v1
        for k in range(n):
            x = a * float(m00[k]) + b * float(m10[k])
            y = a * float(m01[k]) + b * float(m11[k])
            s = x + y
            a, b = x / s, y / s
            r0[k], r1[k] = a, b
        return r0, r1
    h = n // 2
    a00, a01, a10, a11 = m00[0 : 2 * h : 2], m01[0 : 2 * h : 2], m10[0 : 2 * h : 2], m11[0 : 2 * h : 2]
    b00, b01, b10, b11 = m00[1 : 2 * h : 2], m01[1 : 2 * h : 2], m10[1 : 2 * h : 2], m11[1 : 2 * h : 2]
    p00 = a00 * b00 + a01 * b10
    p01 = a00 * b01 + a01 * b11
    p10 = a10 * b00 + a11 * b10
    p11 = a10 * b01 + a11 * b11
    s = p00 + p01
    s += p10
    s += p11
    np.reciprocal(s, out=s)
    p00 *= s
    p01 *= s
    p10 *= s
    p11 *= s
    q0, q1 = prod_scan(v0, v1, p00, p01, p10, p11)
    r0[1 : 2 * h : 2] = q0
    r1[1 : 2 * h : 2] = q1
    ne = (n + 1) // 2
    s0 = np.empty(ne)
    s1 = np.empty(ne)
    s0[0], s1[0] = v0, v1
    s0[1:] = q0[: ne - 1]
    s1[1:] = q1[: ne - 1]
    x = s0 * m00[0::2] + s1 * m10[0::2]
    y = s0 * m01[0::2] + s1 * m11[0::2]
    tot = x + y
    np.divide(x, tot, out=r0[0::2])
    np.divide(y, tot, out=r1[0::2])
    return r0, r1
