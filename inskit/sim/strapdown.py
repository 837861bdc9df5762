"""Strapdown attitude integration from gyro samples: exact rotation-vector update, coning-corrected.

Conventions (``docs/conventions.md``): quaternions are Hamilton, scalar first ``[w, x, y, z]``,
rotating body to reference, so ``v_ref = q * v_body * q^-1`` and ``q' = q * [0, omega_body] / 2``.

One attitude update per gyro sample. The sample's angle increment ``dtheta_k`` (rate times the
sample period; the integral of the rate over the period when it is an average) is turned into the
rotation vector of the step with the two-sample coning correction that uses the previous sample,

    phi_k = dtheta_k + (1/12) dtheta_{k-1} x dtheta_k,

the truncated solution of the Bortz rotation-vector equation for a rate linear in time over the two
samples (Savage 1998, "Strapdown inertial navigation integration algorithm design part 1",
J. Guidance, Control, and Dynamics 21(1), the coning term built from the previous cycle;
Miller 1983, "A new strapdown attitude algorithm", J. Guidance 6(4), derives the two-sample family;
Ignagni 1996, J. Guidance 19(2), the one-plus-previous-sample coefficient 1/12). The step quaternion is then the
exact exponential ``[cos(|phi|/2), sin(|phi|/2) phi/|phi|]`` and ``q_k+1 = q_k * exp(phi_k)``,
renormalized so that rounding cannot let the norm wander. For classical coning of half-angle beta
at rate Omega sampled every h, an integrator without the correction drifts about the cone axis at
``sin^2(beta) (Omega h - sin(Omega h)) / (2 h)`` (~ sin^2 beta Omega^3 h^2 / 12); the correction
leaves ~ ``sin^2(beta) Omega^5 h^4 / 60`` (derived in ``docs/drift.md``; tested).

Speed: the products are associative, so a long record is cut into blocks; each block's product is
built step by step for all blocks and runs at once (one numpy operation per step covers
runs x blocks updates), then the block products are chained. Python-level work is then
~ (block length + number of blocks) steps instead of one per sample.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["Strapdown", "coned_rotation_vectors", "integrate", "quat_conjugate", "quat_from_rotation_vector",
           "quat_multiply", "quat_to_rotation_vector"]

#: weight of the previous-sample coning term (Savage 1998; Ignagni 1990)
CONING_COEFFICIENT = 1.0 / 12.0


def quat_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p * q`` of scalar-first quaternions (last axis 4, broadcast)."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    return np.stack(_qmul(np.moveaxis(p, -1, 0), np.moveaxis(q, -1, 0)), axis=-1)


def _qmul(a, b):
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion)."""
    q = np.array(q, dtype=float, copy=True)
    q[..., 1:] *= -1.0
    return q


def quat_from_rotation_vector(phi: np.ndarray) -> np.ndarray:
    """Exact exponential map: rotation vector [rad] (last axis 3) to a unit quaternion.

    ``[cos(|phi|/2), sin(|phi|/2) phi/|phi|]``; ``np.sinc`` keeps it exact at and near 0.
    """
    phi = np.asarray(phi, dtype=float)
    ang = np.sqrt(np.einsum("...i,...i->...", phi, phi))
    w = np.cos(0.5 * ang)
    s = 0.5 * np.sinc(ang / (2.0 * math.pi))  # sin(ang/2)/ang
    return np.concatenate([w[..., None], s[..., None] * phi], axis=-1)


def quat_to_rotation_vector(q: np.ndarray) -> np.ndarray:
    """Logarithm map: unit quaternion to its rotation vector [rad], angle in [0, pi]."""
    q = np.asarray(q, dtype=float)
    q = np.where(q[..., :1] < 0, -q, q)  # q and -q are one rotation: take the short way
    v = q[..., 1:]
    sv = np.sqrt(np.einsum("...i,...i->...", v, v))
    ang = 2.0 * np.arctan2(sv, q[..., 0])
    # ang / sin(ang/2) -> 2 as the angle -> 0
    scale = np.where(sv > 1e-12, ang / np.where(sv > 1e-12, sv, 1.0), 2.0 / np.maximum(q[..., 0], 1e-300))
    return scale[..., None] * v


def coned_rotation_vectors(dtheta: np.ndarray, previous: np.ndarray | None = None,
                           coning: bool = True) -> np.ndarray:
    """Step rotation vectors from angle increments: ``dtheta_k + (1/12) dtheta_{k-1} x dtheta_k``.

    Parameters
    ----------
    dtheta : array (..., n, 3)
        Angle increments [rad] of consecutive samples.
    previous : array (..., 3), optional
        The increment before ``dtheta[..., 0, :]`` (streaming); zero (a start from rest) if None.
    coning : bool
        False: ``phi_k = dtheta_k`` (no correction; for comparison).
    """
    dtheta = np.asarray(dtheta, dtype=float)
    if not coning:
        return dtheta
    prev = np.empty_like(dtheta)
    prev[..., 1:, :] = dtheta[..., :-1, :]
    prev[..., 0, :] = 0.0 if previous is None else previous
    return dtheta + CONING_COEFFICIENT * np.cross(prev, dtheta)


def _normalize(c):
    # products of unit quaternions leave |q|^2 = 1 + e with e ~ 1e-16 per step: one Newton step
    # of 1/sqrt, (3 - |q|^2)/2, restores the norm to rounding (error O(e^2)) without a sqrt
    f = 1.5 - 0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3])
    return tuple(x * f for x in c)


#: below this squared step angle [rad^2] the series of cos(a/2) and sin(a/2)/a are exact to rounding
_SERIES_MAX_ANGLE2 = 0.04


def _half_angle_series(a2):
    """cos(a/2) and sin(a/2)/a from a^2, Taylor to a^8.

    The first omitted terms are a^10/(2^10 10!) and a^10/(2^11 11!): at a = 0.2 rad that is
    < 3e-17, below double rounding; numpy's sin/cos/sqrt cost ~30 times a multiply-add here.
    """
    w = 1.0 + a2 * (-1.0 / 8 + a2 * (1.0 / 384 + a2 * (-1.0 / 46080 + a2 * (1.0 / 10321920))))
    s = 0.5 + a2 * (-1.0 / 48 + a2 * (1.0 / 3840 + a2 * (-1.0 / 645120 + a2 * (1.0 / 185794560))))
    return w, s


def _step_components(dx, dy, dz, previous, coning: bool):
    """Step quaternions of increments (three (R, n) arrays), as four (R, n) component arrays.

    The same arithmetic as :func:`coned_rotation_vectors` then :func:`quat_from_rotation_vector`,
    written on components: it is the inner loop of every Monte Carlo run.
    """
    px, py, pz = dx, dy, dz
    if coning:
        c = CONING_COEFFICIENT
        px, py, pz = dx.copy(), dy.copy(), dz.copy()
        # sample k against sample k-1 within the chunk, then the first against the last one fed
        ax, ay, az = dx[:, :-1], dy[:, :-1], dz[:, :-1]
        bx, by, bz = dx[:, 1:], dy[:, 1:], dz[:, 1:]
        px[:, 1:] += c * (ay * bz - az * by)
        py[:, 1:] += c * (az * bx - ax * bz)
        pz[:, 1:] += c * (ax * by - ay * bx)
        qx, qy, qz = previous
        px[:, 0] += c * (qy * dz[:, 0] - qz * dy[:, 0])
        py[:, 0] += c * (qz * dx[:, 0] - qx * dz[:, 0])
        pz[:, 0] += c * (qx * dy[:, 0] - qy * dx[:, 0])
    a2 = px * px + py * py + pz * pz
    w, s = _half_angle_series(a2)
    big = a2 > _SERIES_MAX_ANGLE2
    if big.any():  # steps of more than 0.2 rad: the closed form, only where needed
        ang = np.sqrt(a2[big])
        w[big] = np.cos(0.5 * ang)
        s[big] = np.sin(0.5 * ang) / ang
    return w, s * px, s * py, s * pz


def _block_scan(q0: np.ndarray, comps, block: int, keep_all: bool):
    """Chain step quaternions: q_k = q0 * dq_0 * ... * dq_k.

    q0 (R, 4); ``comps`` the four (R, n) components of the steps, n a multiple of ``block``.
    Returns the attitude after every step (keep_all) or after steps block-1, 2 block-1, ...,
    shape (R, n or n/block, 4), and the last attitude (R, 4).
    """
    r, n = comps[0].shape
    nb = n // block
    # (L, 4, R*B): the step j of every block and run side by side, contiguous for the loop
    steps = np.empty((block, 4, r, nb))
    for i, c in enumerate(comps):
        steps[:, i] = c.reshape(r, nb, block).transpose(2, 0, 1)
    steps = steps.reshape(block, 4, r * nb)
    acc = tuple(steps[0])
    kept = np.empty_like(steps) if keep_all else None
    if keep_all:
        kept[0] = steps[0]
    for j in range(1, block):
        acc = _qmul(acc, steps[j])
        if keep_all:
            kept[j] = np.stack(acc)
    acc = _normalize(acc)
    local = np.stack(acc).reshape(4, r, nb)
    # chain the blocks: prefix[b] = q0 * local[0] * ... * local[b]
    prefix = np.empty((4, r, nb))
    cur = tuple(np.moveaxis(np.asarray(q0, dtype=float), -1, 0))
    for b in range(nb):
        if keep_all:
            prefix[:, :, b] = cur  # the attitude at the start of block b
        cur = _normalize(_qmul(cur, tuple(local[:, :, b])))
        if not keep_all:
            prefix[:, :, b] = cur
    last = np.stack(cur, axis=-1)
    if not keep_all:
        return prefix.transpose(1, 2, 0), last
    kept = kept.reshape(block, 4, r, nb)
    start = tuple(prefix[:, None, :, :])  # (1, R, B) per component against (L, R, B)
    full = _normalize(_qmul(start, tuple(kept.transpose(1, 0, 2, 3))))
    return np.stack(full, axis=-1).transpose(1, 2, 0, 3).reshape(r, n, 4), last


#: elements per component array in one pass: temporaries stay in cache (and below the allocator's
#: mmap threshold), which on a loaded machine is worth several times the speed of whole arrays
_CHUNK_ELEMENTS = 32768


def _divisor_near(n: int, target: int) -> int:
    """The largest divisor of n not above target (>= 1)."""
    for d in range(max(1, min(n, target)), 0, -1):
        if n % d == 0:
            return d
    return 1


class Strapdown:
    """Streaming coning-corrected attitude integrator for many runs at once.

    Parameters
    ----------
    runs : int
        Number of independent runs integrated side by side.
    q0 : array (4,) or (runs, 4), optional
        Initial attitude (body to reference); identity if None.
    coning : bool
        Apply the two-sample coning correction (module docstring).
    compiled : bool
        Strided updates (``update(..., stride=s)``, the Monte Carlo's) by the compiled loop of
        :mod:`inskit.sim._kernel`: the same arithmetic in order, equal to rounding.
    threads : int or None
        Threads of the compiled loop over blocks of runs (None: every core; 1: this thread).

    Attributes
    ----------
    q : ndarray (runs, 4)
        Attitude after the last increment fed.
    """

    def __init__(self, runs: int, q0=None, coning: bool = True, compiled: bool = False,
                 threads: int | None = 1) -> None:
        if runs < 1:
            raise InputError(f"Strapdown needs at least one run, got {runs}")
        q = np.zeros((runs, 4))
        q[:, 0] = 1.0
        if q0 is not None:
            q0 = np.asarray(q0, dtype=float)
            q = np.broadcast_to(q0 / np.linalg.norm(q0, axis=-1, keepdims=True), (runs, 4)).copy()
        self.q = q
        self.coning = bool(coning)
        self._prev = (np.zeros(runs), np.zeros(runs), np.zeros(runs))
        # the compiled loop (inskit.sim._kernel) for strided updates: worth its load time on long jobs
        self.compiled = bool(compiled)
        self.threads = threads

    def update(self, dtheta_rad: np.ndarray, stride: int | None = None) -> np.ndarray:
        """Feed angle increments (runs, n, 3) [rad]; return attitudes after them.

        ``stride=None``: after every increment, (runs, n, 4). ``stride=s`` (n a multiple of s):
        after increments s-1, 2s-1, ..., (runs, n/s, 4), which is faster and what Monte Carlo uses.
        """
        d = np.asarray(dtheta_rad, dtype=float)
        if d.ndim != 3 or d.shape[0] != self.q.shape[0] or d.shape[2] != 3:
            raise InputError(f"Strapdown.update expects (runs={self.q.shape[0]}, n, 3) increments, got {d.shape}")
        return self.update_axes(*(np.ascontiguousarray(d[..., i]) for i in range(3)), stride=stride)

    def update_pieces(self, pieces, true_inc: np.ndarray, bias_dt: np.ndarray | None, stride: int) -> np.ndarray:
        """:meth:`update_axes` (compiled, strided) of the increments ``pieces`` of
        :meth:`~inskit.sim.noise.NoiseGenerator.increment_pieces` plus ``true_inc`` (3, n) less
        ``bias_dt`` (3, runs) [rad], summed inside the compiled loop (the same bits)."""
        from ._kernel import scan_fused

        r, n = pieces.z.shape[1], pieces.z.shape[2]
        if r != self.q.shape[0] or not self.compiled or stride < 1 or n % stride:
            raise InputError(f"Strapdown.update_pieces needs the compiled loop, runs={self.q.shape[0]} and a "
                             f"stride dividing the {n} increments")
        prev = np.stack(self._prev, axis=-1)
        out = scan_fused(pieces, true_inc, bias_dt, self.q, prev, stride, self.coning, threads=self.threads)
        self._prev = (prev[:, 0].copy(), prev[:, 1].copy(), prev[:, 2].copy())
        return out

    def update_axes(self, dx: np.ndarray, dy: np.ndarray, dz: np.ndarray, stride: int | None = None) -> np.ndarray:
        """:meth:`update` with the increments given per axis, three (runs, n) arrays [rad]."""
        r, n = dx.shape
        if r != self.q.shape[0] or dy.shape != dx.shape or dz.shape != dx.shape:
            raise InputError(f"Strapdown.update_axes expects three (runs={self.q.shape[0]}, n) arrays")
        if n == 0:
            return np.empty((r, 0, 4))
        if stride is not None and (stride < 1 or n % stride):
            raise InputError(f"stride {stride} does not divide the {n} increments given")
        if self.compiled and stride is not None:
            from ._kernel import scan_strided

            prev = np.stack(self._prev, axis=-1)
            out = scan_strided(dx, dy, dz, self.q, prev, stride, self.coning, threads=self.threads)
            self._prev = (prev[:, 0].copy(), prev[:, 1].copy(), prev[:, 2].copy())
            return out
        target = max(1, _CHUNK_ELEMENTS // r)
        if stride is None:
            m = min(n, target)
        elif stride <= target:
            m = stride * max(1, target // stride)
        else:
            m = _divisor_near(stride, target)
        outs = []
        for a in range(0, n, m):
            b = min(n, a + m)
            comps = _step_components(dx[:, a:b], dy[:, a:b], dz[:, a:b], self._prev, self.coning)
            self._prev = (dx[:, b - 1].copy(), dy[:, b - 1].copy(), dz[:, b - 1].copy())
            ln = b - a
            if stride is None:
                blk = _divisor_near(ln, max(1, int(math.sqrt(ln))))
                out, self.q = _block_scan(self.q, comps, blk, keep_all=True)
                outs.append(out)
            elif stride <= m:
                out, self.q = _block_scan(self.q, comps, stride, keep_all=False)
                outs.append(out)
            else:
                _, self.q = _block_scan(self.q, comps, _divisor_near(ln, max(1, int(math.sqrt(ln)))),
                                        keep_all=False)
                if b % stride == 0:
                    outs.append(self.q[:, None, :].copy())
        return np.concatenate(outs, axis=1)


def integrate(rate_rad_s: np.ndarray, dt_s: float, q0=None, coning: bool = True) -> np.ndarray:
    """Attitude from gyro rate samples: ``(n, 3)`` or ``(runs, n, 3)`` [rad/s] every ``dt_s`` [s].

    Each sample is taken as the mean rate over its period (angle increment = rate * dt). Returns
    the attitude before the first sample and after each, ``(n + 1, 4)`` or ``(runs, n + 1, 4)``.
    """
    rate = np.asarray(rate_rad_s, dtype=float)
    single = rate.ndim == 2
    if single:
        rate = rate[None]
    if rate.ndim != 3 or rate.shape[-1] != 3:
        raise InputError(f"integrate expects rates of shape (n, 3) or (runs, n, 3), got {np.shape(rate_rad_s)}")
    if not (dt_s > 0 and math.isfinite(dt_s)):
        raise InputError(f"integrate: dt_s must be a positive number, got {dt_s}")
    sd = Strapdown(rate.shape[0], q0=q0, coning=coning)
    start = sd.q.copy()
    out = np.concatenate([start[:, None, :], sd.update(rate * dt_s)], axis=1)
    return out[0] if single else out
