"""Categorical hidden Markov model whose transition matrix may change at every step, and its online filter."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from perception.errors import MalformedInputError
from perception.hmm.scan import backtrack2, prod_scan, viterbi2_chunked, viterbi2_diff_scan
from perception.hmm.validate import (
    PROB_FLOOR,
    as_obs,
    check_emissions,
    check_prob_vector,
    check_stochastic,
)

__all__ = ["TIE_TOL", "BaseHMM", "DiscreteHMM", "OnlineFilter"]

TIE_TOL = 1e-7  # log-probability differences up to this count as Viterbi ties
_SCAN_MAX_BATCH = 256  # two-state batches at least this big use the time loop instead of the scan
_CHUNK_MIN = 64  # chunked Viterbi: at least this many steps per chunk (else the plain scan)
_MAX_LANES = 8192  # chunked Viterbi: at most this many chunks side by side


@dataclass(frozen=True)
class _Prepared:
    """Validated inputs: obs (B, N) intp, batch shape, log transitions broadcastable to (B, N, K, K)."""

    obs: NDArray[np.intp]
    batch_shape: tuple[int, ...]
    log_trans: NDArray[np.float64]  # (Bt, Nt, K, K) with Bt in {1, B}, Nt in {1, N}

    @property
    def n_seq(self) -> int:
        return self.obs.shape[0]

    @property
    def n_steps(self) -> int:
        return self.obs.shape[1]


class BaseHMM:
    """Categorical HMM machinery with per-step transition matrices, decoded and filtered in log space.

    The shared core of :class:`DiscreteHMM` and the thesis mood model: validation, Viterbi, forward filter
    and smoother, each method taking transition matrices that the subclass has already resolved.

    Args:
        startprob: Start distribution (K,); normalised to sum 1.
        emissionprob: Emission probabilities (K, M), ``[i, m] = P(symbol m | state i)``; rows normalised.
        transmat: Default transition matrix (K, K), used when a method gets no ``transitions``; uniform
            when omitted. Rows must sum to 1.
        tie_tol: Log-probability difference up to which two Viterbi candidates count as tied (ties go
            to the lower state index; see docs/mood.md).

    Attributes:
        startprob_: (K,) start distribution.
        emissionprob_: (K, M) emission probabilities.
        transmat_: (K, K) default transition matrix.
        n_components: Number of hidden states K.
        n_features: Number of symbols M.
    """

    def __init__(
        self,
        startprob: ArrayLike,
        emissionprob: ArrayLike,
        transmat: ArrayLike | None = None,
        *,
        tie_tol: float = TIE_TOL,
    ) -> None:
        self.emissionprob_ = check_emissions(emissionprob)
        k, m = self.emissionprob_.shape
        self.startprob_ = check_prob_vector("startprob", startprob, k)
        if transmat is None:
            self.transmat_ = np.full((k, k), 1.0 / k)
        else:
            t = np.asarray(transmat, dtype=np.float64)
            if t.shape != (k, k):
                raise MalformedInputError(f"transmat must have shape ({k}, {k}), got {t.shape}")
            check_stochastic("transmat", t, k)
            self.transmat_ = t
        if not (np.isfinite(tie_tol) and tie_tol >= 0):
            raise MalformedInputError(f"tie_tol must be a finite non-negative number, got {tie_tol}")
        self.tie_tol = float(tie_tol)
        self.n_components = k
        self.n_features = m
        for arr in (self.emissionprob_, self.startprob_, self.transmat_):
            arr.setflags(write=False)
        self._log_start = np.log(np.maximum(self.startprob_, PROB_FLOOR))
        emit = np.maximum(self.emissionprob_, PROB_FLOOR)
        # Column M (where validation puts MISSING) is the "no evidence" symbol: probability 1 in every state.
        self._emit_ext = np.concatenate([emit, np.ones((k, 1))], axis=1)
        self._log_emit_ext = np.log(self._emit_ext)

    # ---------------------------------------------------------------- input preparation

    def _prepare(self, obs: ArrayLike, transitions: ArrayLike | None) -> _Prepared:
        o = as_obs(obs, self.n_features)
        batch_shape = o.shape[:-1]
        n = o.shape[-1]
        o2 = o.reshape(-1, n)
        k = self.n_components
        if transitions is None:
            trans = self.transmat_.reshape(1, 1, k, k)
        else:
            trans = np.asarray(transitions, dtype=np.float64)
            check_stochastic("transitions", trans, k)
            if trans.ndim == 2:
                trans = trans.reshape(1, 1, k, k)
            else:
                if trans.shape[-3] != n:
                    raise MalformedInputError(
                        f"transitions has {trans.shape[-3]} steps (shape {trans.shape}) but obs has {n} "
                        f"(shape {o.shape})"
                    )
                lead = trans.shape[:-3]
                try:
                    np.broadcast_shapes(lead, batch_shape)
                    if np.broadcast_shapes(lead, batch_shape) != batch_shape:
                        raise ValueError
                except ValueError:
                    raise MalformedInputError(
                        f"transitions batch shape {lead} does not match obs batch shape {batch_shape}"
                    ) from None
                if math.prod(lead) == 1:
                    trans = trans.reshape(1, n, k, k)
                else:
                    trans = np.broadcast_to(trans, (*batch_shape, n, k, k)).reshape(-1, n, k, k)
        log_trans = np.log(np.maximum(trans, PROB_FLOOR))
        return _Prepared(o2, batch_shape, log_trans)

    def _log_emit_steps(self, obs: NDArray[np.intp]) -> NDArray[np.float64]:
        """Log emissions (B, N, K) for validated obs (B, N)."""
        return np.moveaxis(self._log_emit_ext[:, obs], 0, -1)

    # ---------------------------------------------------------------- Viterbi

    def log_joint(self, obs: ArrayLike, states: ArrayLike, transitions: ArrayLike | None = None) -> float | NDArray[np.float64]:
        """Log joint probability log P(states, obs) of given state paths (with the same floors as decoding).

        Args:
            obs: Symbols (N,) or (B, N).
            states: Hidden states, same shape as ``obs``, ints 0..K-1.
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            float for a single sequence, (B,) array for a batch.
        """
        prep = self._prepare(obs, transitions)
        s = np.asarray(states)
        if s.shape != np.shape(obs):
            raise MalformedInputError(f"states must have the shape of obs {np.shape(obs)}, got {s.shape}")
        if not np.issubdtype(s.dtype, np.integer) or ((s < 0) | (s >= self.n_components)).any():
            raise MalformedInputError(f"states must be ints 0..{self.n_components - 1}")
        logp = self._path_log_prob(prep, s.reshape(prep.obs.shape))
        return float(logp[0]) if prep.batch_shape == () else logp.reshape(prep.batch_shape)

    def _path_log_prob(self, prep: _Prepared, path: NDArray[np.integer]) -> NDArray[np.float64]:
        b, n = prep.obs.shape
        p = path.astype(np.intp, copy=False)
        m1 = self.n_features + 1
        total = self._log_start[p[:, 0]]
        total = total + self._log_emit_ext.ravel()[p * m1 + prep.obs].sum(axis=1)
        if n > 1:
            lt = prep.log_trans
            bt, nt, k, _ = lt.shape
            idx = p[:, :-1] * k + p[:, 1:]  # (B, N-1)
            if bt == 1 and nt == 1:
                total = total + lt.ravel()[idx].sum(axis=1)
            else:
                flat = lt.reshape(bt, nt, k * k)
                rows = np.arange(b)[:, None] if bt > 1 else 0
                cols = np.arange(1, n)[None, :] if nt > 1 else 0
                total = total + flat[rows, cols, idx].sum(axis=1)
        return total

    def _viterbi(
        self, prep: _Prepared, with_score: bool = False
    ) -> tuple[NDArray[np.int8], NDArray[np.float64] | None]:
        """Best paths (B, N) and, if asked, their log joint probabilities (B,) (else None)."""
        score = None
        if self.n_components == 2 and prep.n_seq < _SCAN_MAX_BATCH and prep.n_steps > 1:
            path, score = self._viterbi2_scan(prep, with_score)
        elif self.n_components == 2:
            path = self._viterbi2_loop(prep)
        else:
            path = self._viterbi_loop(prep)
        if with_score and score is None:
            score = self._path_log_prob(prep, path)
        return path, score

    def _viterbi_loop(self, prep: _Prepared) -> NDArray[np.int8]:
        """Plain log-space recursion over time, vectorised over the batch; any number of states."""
        obs = prep.obs
        b, n = obs.shape
        k = self.n_components
        tol = self.tie_tol
        le = self._log_emit_steps(obs)  # (B, N, K)
        lt = prep.log_trans
        delta = self._log_start[None, :] + le[:, 0]
        psi = np.zeros((n, b, k), dtype=np.int8)
        for t in range(1, n):
            a = lt[:, t if lt.shape[1] > 1 else 0]  # (Bt, K, K)
            cand = delta[:, :, None] + a  # (B, K_prev, K)
            best = cand.max(axis=1)
            psi[t] = np.argmax(cand >= (best - tol)[:, None, :], axis=1)
            delta = best + le[:, t]
        path = np.empty((b, n), dtype=np.int8)
        path[:, -1] = np.argmax(delta >= (delta.max(axis=1) - tol)[:, None], axis=1)
        rows = np.arange(b)
        for t in range(n - 1, 0, -1):
            path[:, t - 1] = psi[t, rows, path[:, t]]
        return path

    def _trans_components(
        self, prep: _Prepared
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Two-state log transitions as (Bt, Nt) arrays la00, la01, la10, la11."""
        lt = prep.log_trans
        return lt[..., 0, 0], lt[..., 0, 1], lt[..., 1, 0], lt[..., 1, 1]

    def _ediff_steps(self, obs: NDArray[np.intp]) -> NDArray[np.float64]:
        table = self._log_emit_ext[0] - self._log_emit_ext[1]
        return table[obs]

    def _viterbi2_loop(self, prep: _Prepared) -> NDArray[np.int8]:
        """Two-state recursion over time in difference form, vectorised over the batch (time-major)."""
        obs = prep.obs
        b, n = obs.shape
        tol = self.tie_tol
        e_t = self._ediff_steps(np.ascontiguousarray(obs.T))  # (N, B)
        la00, la01, la10, la11 = self._trans_components(prep)  # (Bt, Nt)
        # d_n = max(d, lo) - max(d, hi) + k_n, lo = la10 - la00, hi = la11 - la01, k = la00 - la01 + ediff.
        lo = np.ascontiguousarray((la10 - la00).T)  # (Nt, Bt)
        hi = np.ascontiguousarray((la11 - la01).T)
        k = (la00 - la01).T + e_t  # (N, B)
        lo_t, hi_t = lo - tol, hi - tol
        d = np.full(b, self._log_start[0] - self._log_start[1]) + e_t[0]
        psi0 = np.zeros((n, b), dtype=np.bool_)
        psi1 = np.zeros((n, b), dtype=np.bool_)
        varying = lo.shape[0] > 1
        t1 = np.empty(b)
        for t in range(1, n):
            j = t if varying else 0
            np.less(d, lo_t[j], out=psi0[t])
            np.less(d, hi_t[j], out=psi1[t])
            np.maximum(d, lo[j], out=t1)
            np.maximum(d, hi[j], out=d)
            np.subtract(t1, d, out=d)
            d += k[t]
        x = np.empty((n, b), dtype=np.int8)
        x[-1] = d < -tol
        for t in range(n - 1, 0, -1):
            x[t - 1] = np.where(x[t] != 0, psi1[t], psi0[t])
        return np.ascontiguousarray(x.T)

    def _flat_components(
        self, prep: _Prepared
    ) -> tuple[NDArray[np.intp], tuple[NDArray[np.float64] | float, ...]]:
        """Concatenate the batch into one sequence; reset steps get transition rows equal to the start.

        Returns the flat obs (T,) and the log transitions la00, la01, la10, la11 for flat steps 1..T-1
        (arrays of length T-1, or floats when constant).
        """
        obs = prep.obs
        b, n = obs.shape
        flat = obs.reshape(-1)
        la = self._trans_components(prep)
        bt, nt = la[0].shape
        if b == 1 and nt == 1:
            return flat, tuple(float(c[0, 0]) for c in la)
        comps = []
        ls = self._log_start
        reset = (ls[0], ls[1], ls[0], ls[1])
        for c, r in zip(la, reset):
            full = np.empty((b, n))
            full[:] = c if nt > 1 else c[:, :1]  # broadcast (Bt, Nt) -> (B, N)
            full[:, 0] = r
            comps.append(full.reshape(-1)[1:])
        return flat, tuple(comps)

    def _viterbi2_scan(
        self, prep: _Prepared, with_score: bool = False
    ) -> tuple[NDArray[np.int8], NDArray[np.float64] | None]:
        """Two-state Viterbi over the concatenated batch: clamp scan, chunked lanes for long inputs."""
        b, n = prep.obs.shape
        tol = self.tie_tol
        flat, (la00, la01, la10, la11) = self._flat_components(prep)
        lo = np.subtract(la10, la00)
        hi = np.subtract(la11, la01)
        m = flat.shape[0] - 1
        table = self._log_emit_ext[0] - self._log_emit_ext[1]
        d0 = float(self._log_start[0] - self._log_start[1] + table[flat[0]])
        n_lanes = min(m // _CHUNK_MIN, _MAX_LANES)
        constant = np.ndim(la00) == 0
        single = b == 1 and constant
        if n_lanes >= 2:
            k_in: Any
            if constant:
                k_in = (table + (la00 - la01), flat[1:])
            else:
                k_in = np.add(np.subtract(la00, la01), table[flat[1:]])
            want_d = with_score and not single
            x, d, d_prev, d_tail = viterbi2_chunked(d0, lo, hi, k_in, tol, n_lanes, want_d)
        else:
            d = viterbi2_diff_scan(d0, lo, hi, np.add(np.subtract(la00, la01), table[flat[1:]]))
            dp = d[:-1]
            psi0 = dp < np.subtract(lo, tol)
            psi1 = dp < np.subtract(hi, tol)
            x = backtrack2(psi0, psi1, int(d[-1] < -tol), with_swaps=bool(np.any(np.greater(lo, hi))))
            single = False
        if not with_score:
            return x.reshape(b, n), None
        # delta_n(1) = delta_{n-1}(1) + max(d_{n-1} + la01, la11) + le_n(1); a reset step adds the previous
        # sequence's final max(d, 0) on top of its own start term, which the per-sequence sum takes back.
        le1 = self._log_emit_ext[1]
        if single:
            # One sequence, constant transitions: the sum needs no time order (chunk layout + tail).
            total = float(np.maximum(d_prev + la01, la11).sum())
            total += float(np.maximum(d_tail[:-1] + la01, la11).sum())
            counts = np.bincount(flat, minlength=le1.shape[0])
            total += float(counts @ le1) + self._log_start[1] + max(float(d_tail[-1]), 0.0)
            return x.reshape(b, n), np.array([total])
        assert d is not None
        term = np.empty(flat.shape[0])
        term[0] = self._log_start[1]
        np.maximum(d[:-1] + la01, la11, out=term[1:])
        term += le1[flat]
        ends = d[n - 1 :: n]  # d at the last step of each sequence
        score = term.reshape(b, n).sum(axis=1) + np.maximum(ends, 0.0)
        score[1:] -= np.maximum(ends[:-1], 0.0)
        return x.reshape(b, n), score

    # ---------------------------------------------------------------- forward filter and smoother

    def filter_proba(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> NDArray[np.float64]:
        """Filtered posteriors P(x_n = i | obs_0..n) by the normalised forward algorithm.

        Args:
            obs: Symbols (N,) or (B, N).
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            (..., N, K) posteriors; each row sums to 1.
        """
        prep = self._prepare(obs, transitions)
        alpha, _ = self._forward(prep)
        return alpha.reshape(*np.shape(obs), self.n_components)

    def _emit_steps(self, obs: NDArray[np.intp]) -> NDArray[np.float64]:
        return np.moveaxis(self._emit_ext[:, obs], 0, -1)  # (B, N, K)

    def _forward(self, prep: _Prepared) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Filtered posteriors (B, N, K) and log-likelihoods (B,)."""
        if self.n_components == 2 and prep.n_seq < _SCAN_MAX_BATCH and prep.n_steps > 1:
            return self._forward2_scan(prep)
        return self._forward_loop(prep)

    def _forward_loop(self, prep: _Prepared) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        obs = prep.obs
        b, n = obs.shape
        e = self._emit_steps(obs)
        trans = np.exp(prep.log_trans)  # floored probabilities
        alpha = np.empty((b, n, self.n_components))
        a = np.exp(self._log_start)[None, :] * e[:, 0]
        c = a.sum(axis=1)
        loglik = np.log(c)
        alpha[:, 0] = a / c[:, None]
        for t in range(1, n):
            m = trans[:, t if trans.shape[1] > 1 else 0]  # (Bt, K, K)
            a = np.einsum("bi,bij->bj", alpha[:, t - 1], np.broadcast_to(m, (b, *m.shape[1:]))) * e[:, t]
            c = a.sum(axis=1)
            loglik += np.log(c)
            alpha[:, t] = a / c[:, None]
        return alpha, loglik

    def _backward(self, prep: _Prepared) -> NDArray[np.float64]:
        """Backward messages (B, N, K), each normalised to sum 1 (scale does not matter for posteriors)."""
        if self.n_components == 2 and prep.n_seq < _SCAN_MAX_BATCH and prep.n_steps > 1:
            beta = self._backward2_scan(prep)
            if np.isfinite(beta).all():
                return beta
        return self._backward_loop(prep)

    def _backward_loop(self, prep: _Prepared) -> NDArray[np.float64]:
        obs = prep.obs
        b, n = obs.shape
        k = self.n_components
        e = self._emit_steps(obs)
        trans = np.exp(prep.log_trans)
        beta = np.empty((b, n, k))
        beta[:, -1] = 1.0 / k
        for t in range(n - 1, 0, -1):
            m = np.broadcast_to(trans[:, t if trans.shape[1] > 1 else 0], (b, k, k))
            v = np.einsum("bij,bj->bi", m, e[:, t] * beta[:, t])
            beta[:, t - 1] = v / v.sum(axis=1, keepdims=True)
        return beta

    def _flat_prob_matrices(
        self, prep: _Prepared
    ) -> tuple[NDArray[np.intp], NDArray[np.float64], tuple[NDArray[np.float64], ...]]:
        """Flat obs (T,), emission probabilities (T, 2) and matrices m_ij = a_ij e_j for flat steps 1..T-1."""
        flat, la = self._flat_components(prep)
        e = self._emit_ext[:, flat]  # (2, T)
        a00, a01, a10, a11 = (np.exp(c) for c in la)
        e0, e1 = e[0, 1:], e[1, 1:]
        return flat, e, (a00 * e0, a01 * e1, a10 * e0, a11 * e1)

    def _forward2_scan(self, prep: _Prepared) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        b, n = prep.obs.shape
        flat, e, (m00, m01, m10, m11) = self._flat_prob_matrices(prep)
        start = np.exp(self._log_start)
        v = start * e[:, 0]
        c0 = v.sum()
        v /= c0
        r0, r1 = prod_scan(float(v[0]), float(v[1]), m00, m01, m10, m11)
        alpha = np.empty((flat.shape[0], 2))
        alpha[0] = v
        alpha[1:, 0] = r0
        alpha[1:, 1] = r1
        if not np.isfinite(alpha).all():  # only for numerically impossible sequences: use the loop
            return self._forward_loop(prep)
        # Per-step normalisers c_n = sum_j e_n(j) sum_i alpha_{n-1}(i) a_n(i, j), from the filtered values.
        c = np.empty(flat.shape[0])
        c[0] = c0
        c[1:] = alpha[:-1, 0] * (m00 + m01) + alpha[:-1, 1] * (m10 + m11)
        loglik = np.log(c).reshape(b, n).sum(axis=1)
        return alpha.reshape(b, n, 2), loglik

    def _backward2_scan(self, prep: _Prepared) -> NDArray[np.float64]:
        b, n = prep.obs.shape
        flat, _, (m00, m01, m10, m11) = self._flat_prob_matrices(prep)
        # beta_{n-1} = M_n beta_n: as a row-vector prefix product over reversed, transposed matrices.
        r0, r1 = prod_scan(0.5, 0.5, m00[::-1], m10[::-1], m01[::-1], m11[::-1])
        beta = np.empty((flat.shape[0], 2))
        beta[-1] = 0.5
        beta[:-1, 0] = r0[::-1]
        beta[:-1, 1] = r1[::-1]
        return beta.reshape(b, n, 2)

    # ---------------------------------------------------------------- resolved-transition entry points

    def _best_path(self, obs: ArrayLike, transitions: ArrayLike | None) -> NDArray[np.int8]:
        return self._viterbi(self._prepare(obs, transitions))[0].reshape(np.shape(obs))

    def _decode(self, obs: ArrayLike, transitions: ArrayLike | None) -> tuple[float | NDArray[np.float64], NDArray[np.int8]]:
        prep = self._prepare(obs, transitions)
        path, logp = self._viterbi(prep, with_score=True)
        states = path.reshape(np.shape(obs))
        if prep.batch_shape == ():
            return float(logp[0]), states
        return logp.reshape(prep.batch_shape), states

    def _smoothed(self, obs: ArrayLike, transitions: ArrayLike | None) -> NDArray[np.float64]:
        prep = self._prepare(obs, transitions)
        alpha, _ = self._forward(prep)
        beta = self._backward(prep)
        post = alpha * beta
        post /= post.sum(axis=-1, keepdims=True)
        return post.reshape(*np.shape(obs), self.n_components)

    def _loglik(self, obs: ArrayLike, transitions: ArrayLike | None) -> float | NDArray[np.float64]:
        prep = self._prepare(obs, transitions)
        _, loglik = self._forward(prep)
        return float(loglik[0]) if prep.batch_shape == () else loglik.reshape(prep.batch_shape)


class DiscreteHMM(BaseHMM):
    """Categorical HMM with per-step transition matrices (hmmlearn-shaped API).

    Args and attributes as :class:`BaseHMM`.
    """

    def viterbi(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> NDArray[np.int8]:
        """Most likely hidden-state path (true Viterbi with back-tracking).

        Args:
            obs: Symbols (N,) or (B, N) ints, ``MISSING`` or masked for no observation.
            transitions: Per-step transition matrices (see docs/mood.md), or None for ``transmat_``.

        Returns:
            States (..., N) int8 (the shape of ``obs``).
        """
        return self._best_path(obs, transitions)

    def decode(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> tuple[float | NDArray[np.float64], NDArray[np.int8]]:
        """hmmlearn-shaped Viterbi: ``(log_prob, states)``.

        Args:
            obs: Symbols (N,) or (B, N).
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            ``log_prob``: log joint probability of the best path and the observations (float, or (B,)
            array for batched obs); ``states``: (..., N) int8.
        """
        return self._decode(obs, transitions)

    def predict_proba(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> NDArray[np.float64]:
        """Smoothed posteriors P(x_n = i | all obs) by forward-backward (as hmmlearn's ``predict_proba``).

        Args:
            obs: Symbols (N,) or (B, N).
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            (..., N, K) posteriors; each row sums to 1.
        """
        return self._smoothed(obs, transitions)

    def score(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> float | NDArray[np.float64]:
        """Log-likelihood log P(obs) (forward algorithm).

        Args:
            obs: Symbols (N,) or (B, N).
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            float for one sequence, (B,) array for a batch.
        """
        return self._loglik(obs, transitions)

    def online(self) -> OnlineFilter:
        """A fresh online forward filter over this model (O(K^2) per step)."""
        return OnlineFilter(self)


class OnlineFilter:
    """Online forward filter: one observation at a time, O(K^2) work and O(K) memory per step.

    ``step`` returns the same posteriors as :meth:`DiscreteHMM.filter_proba` on the sequence so far.

    Args:
        hmm: The model.
    """

    def __init__(self, hmm: BaseHMM) -> None:
        self.hmm = hmm
        self._start = np.exp(hmm._log_start)
        self.reset()

    def reset(self) -> None:
        """Forget everything: the next step is step 0."""
        self.posterior = np.array(self._start)  # P(x_n | obs so far), (K,)
        self.n_steps = 0
        self.log_likelihood = 0.0

    def step(self, obs: int, transmat: ArrayLike | None = None) -> NDArray[np.float64]:
        """Absorb one observation.

        Args:
            obs: Symbol 0..M-1, or ``MISSING``.
            transmat: Transition matrix (K, K) from the previous step to this one; None for ``transmat_``.
                Ignored at step 0.

        Returns:
            Posterior P(x_n = i | obs_0..n), (K,) (a copy).
        """
        hmm = self.hmm
        o = self._symbol(obs)
        m = None
        if self.n_steps > 0 and transmat is not None:
            m = np.asarray(transmat, dtype=np.float64)
            if m.shape != (hmm.n_components,) * 2:
                raise MalformedInputError(
                    f"transmat must have shape {(hmm.n_components,) * 2}, got {m.shape}"
                )
            check_stochastic("transmat", m, hmm.n_components)
        return self._advance(o, m)

    def _symbol(self, obs: int) -> int:
        """Column of ``obs`` in the extended emission table (checked as :func:`as_obs` checks it)."""
        if type(obs) is int and 0 <= obs < self.hmm.n_features:
            return obs  # a valid symbol: what as_obs returns for it, without the array round trip
        return int(as_obs(np.asarray([obs]), self.hmm.n_features)[0])

    def _advance(self, o: int, transmat: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """:meth:`step` for a checked symbol index ``o`` and a checked transition matrix (or None)."""
        hmm = self.hmm
        e = hmm._emit_ext[:, o]
        if self.n_steps == 0:
            a = self._start * e
        else:
            m = hmm.transmat_ if transmat is None else transmat
            a = (self.posterior @ np.maximum(m, PROB_FLOOR)) * e
        c = a.sum()
        self.log_likelihood += math.log(c)
        self.posterior = a / c
        self.n_steps += 1
        return self.posterior.copy()
