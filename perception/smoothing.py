"""Offline smoothing along time (axis 0), edges held: the reference signals of the real-recording checks.

``experiments/ntu_real.py``, ``laban_real.py`` and ``kinect_noise.py`` define "visibly still" wrists with
these filters (gaps interpolated, a running median, then a Gaussian), independently of the tracker's own
filtering in :mod:`perception.lma`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fill_gaps", "gaussian_filter", "median_filter"]


def median_filter(x: np.ndarray, taps: int) -> np.ndarray:
    """Running median of ``taps`` samples (odd) along axis 0, the edge samples repeated outwards."""
    h = taps // 2
    xp = np.pad(x, [(h, h)] + [(0, 0)] * (x.ndim - 1), mode="edge")
    return np.median(np.lib.stride_tricks.sliding_window_view(xp, taps, axis=0), axis=-1)


def gaussian_filter(x: np.ndarray, sigma_frames: float) -> np.ndarray:
    """Gaussian smoothing along axis 0 (kernel to 3 sigma, normalised), the edge samples repeated outwards."""
    r = int(np.ceil(3 * sigma_frames))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma_frames) ** 2)
    k /= k.sum()
    xp = np.pad(x, [(r, r)] + [(0, 0)] * (x.ndim - 1), mode="edge")
    return np.einsum("k...t,t->k...", np.lib.stride_tricks.sliding_window_view(xp, 2 * r + 1, axis=0), k)


def fill_gaps(x: np.ndarray) -> np.ndarray:
    """Linear interpolation over NaN along axis 0, per column (edges held); columns with < 2 values stay."""
    out = np.array(x, dtype=np.float64)
    k = np.arange(out.shape[0])
    flat = out.reshape(out.shape[0], -1)
    for c in range(flat.shape[1]):
        m = np.isfinite(flat[:, c])
        if m.sum() >= 2:
            flat[:, c] = np.interp(k, k[m], flat[m, c])
    return flat.reshape(out.shape)
