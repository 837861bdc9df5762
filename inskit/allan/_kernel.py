"""Sum of squared second differences of a phase record, swept in cache-sized chunks.

The kernel behind both estimators of :mod:`inskit.allan.deviation`: the overlapping one passes the
integrated segment with every lag at once, the non-overlapping one a decimated copy with lag 1.
The caller owns the buffers (``b1`` of one chunk, ``b2`` of two), so a whole sweep allocates
nothing per chunk and the working set stays in L2 cache.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from ..progress import ProgressCallback, report

_CHUNK = 32768  # samples per chunk: the buffers (3 x 256 kB) stay in L2 cache
_DOT_PIECE = 8192  # OpenBLAS runs ddot on one thread up to 10000 elements


def _sum_sq(u: np.ndarray) -> float:
    """sum(u**2) by BLAS ddot on pieces short enough to stay single-threaded: a threaded ddot
    stalls badly when other processes hold the cores, and einsum is slower."""
    total = 0.0
    for i in range(0, u.shape[0], _DOT_PIECE):
        piece = u[i:i + _DOT_PIECE]
        total += float(np.dot(piece, piece))
    return total


def _sum_sq_d2(theta: np.ndarray, lags: Sequence[int], b1: np.ndarray, b2: np.ndarray,
               progress: Optional[ProgressCallback] = None) -> np.ndarray:
    """sum_k (theta[k+2 lag] - 2 theta[k+lag] + theta[k])^2 for each lag, chunk by chunk.

    Forms D[k+lag] - D[k] with the first differences D[k] = theta[k+lag] - theta[k]:
    neighbouring phase values are close, so this loses less than theta2 - 2 theta1 + theta0
    would. Lags below half a chunk are swept together, chunk-major, one subtraction giving D for
    the chunk and its shifted copy (``b2`` holds chunk + lag values). A longer lag walks chains
    k, k + lag, k + 2 lag, ... so that each D is computed once and serves twice, and theta is
    read once from memory. ``progress`` gets :class:`inskit.progress.Progress` events in lags
    (``done`` a fraction of ``len(lags)`` while the short lags are swept together).
    """
    chunk = b1.shape[0]
    n = theta.shape[0]
    totals = np.zeros(len(lags))
    short = [(i, int(lag)) for i, lag in enumerate(lags) if 2 * lag < chunk]
    total = len(lags)
    done = 0.0  # lags' worth of work finished
    pending = 0  # samples swept since the last report
    for k in range(0, n, chunk):
        pending += min(chunk, n - k)
        if progress is not None and short and pending >= 16 * chunk:
            done += len(short) * pending / n
            report(progress, done, total, "lag", "Allan sums")
            pending = 0
        for i, lag in short:
            w = min(chunk, n - 2 * lag - k)
            if w <= 0:
                continue
            u, d = b1[:w], b2[:w + lag]
            np.subtract(theta[k + lag:k + 2 * lag + w], theta[k:k + lag + w], out=d)
            np.subtract(d[lag:], d[:w], out=u)
            totals[i] += _sum_sq(u)
    if progress is not None and short and pending:
        done += len(short) * pending / n
        report(progress, done, total, "lag", "Allan sums")
    d_now, d_next = b2[:chunk], b2[chunk:2 * chunk]
    for i, lag in enumerate(lags):
        lag = int(lag)
        if 2 * lag < chunk:
            continue
        n_terms = n - 2 * lag
        for r in range(0, min(lag, n_terms), chunk):
            tile = min(chunk, lag - r)
            w = min(tile, n_terms - r)
            np.subtract(theta[r + lag:r + lag + w], theta[r:r + w], out=d_now[:w])
            for p in range(r, n_terms, lag):
                w = min(tile, n_terms - p)  # never more than the D held from the last step
                u = b1[:w]
                np.subtract(theta[p + 2 * lag:p + 2 * lag + w], theta[p + lag:p + lag + w],
                            out=d_next[:w])
                np.subtract(d_next[:w], d_now[:w], out=u)
                totals[i] += _sum_sq(u)
                d_now, d_next = d_next, d_now
        if progress is not None:
            done += 1.0
            report(progress, done, total, "lag", "Allan sums")
    return totals
