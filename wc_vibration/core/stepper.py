"""Exact discretisation and a streaming integrator of a :class:`~.statespace.StateSpace`.

Hold: **first-order (FOH, triangle hold)**: the input is taken as linear between two samples. A sampled
acceleration or road profile is a smooth signal seen at instants, and linear interpolation is the
natural reconstruction; it is also what ``scipy.signal.lsim`` assumes, and unlike a zero-order hold it adds
no half-sample delay. The discretisation is exact for that input: one matrix exponential of the block
``[[A h, B h, 0], [0, 0, 1], [0, 0, 0]]`` gives ``Phi = e^{Ah}``, ``G1 = int e^{As} B ds`` and
``G2 = int e^{As} B (h - s)/h ds``, and ``x[k+1] = Phi x[k] + (G1 - G2) u[k] + G2 u[k+1]``.

Intervals are taken in integer nanoseconds (the resolution of ROS stamps), so each distinct interval is
exact; discretisations are kept in a small LRU cache so a stream whose stamps jitter among a few values
does not compute a matrix exponential per sample. Blocks of equal spacing are integrated vectorised in
modal coordinates (one first-order recursion per eigenvalue, ``scipy.signal.lfilter``).

For displacement input, the accelerations of the segments joined to the base by a damper contain
``c/m * dz_base/dt`` (:attr:`StateSpace.Ddot`). The state never needs that derivative, but this output
does: it is estimated by the second-order backward difference over the last three samples (the FOH's
own slope lags half a sample, which costs ~4 % of the seat acceleration at 3.7 Hz and 1 kHz for frame
input; the three-point estimate is O(h^2)).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from .errors import InputError
from .statespace import StateSpace

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class Discrete:
    """FOH discretisation for one interval: ``x+ = Phi x + G0 u + G1 u+`` (shapes (n, n), (n,), (n,))."""

    dt_ns: int
    Phi: np.ndarray
    G0: np.ndarray
    G1: np.ndarray


def discretize_foh(a: np.ndarray, b: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact first-order-hold discretisation of ``x' = A x + B u`` for the interval ``dt_s``.

    Parameters
    ----------
    a : ndarray, shape (n, n)
    b : ndarray, shape (n,)
    dt_s : float
        Interval in s (> 0).

    Returns
    -------
    Phi (n, n), G0 (n,), G1 (n,)
        ``x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1]``.
    """
    if not (np.isfinite(dt_s) and dt_s > 0):
        raise InputError(f"sample interval {dt_s!r} s must be finite and > 0")
    n = a.shape[0]
    block = np.zeros((n + 2, n + 2))
    block[:n, :n] = a * dt_s
    block[:n, n] = b * dt_s
    block[n, n + 1] = 1.0
    e = scipy.linalg.expm(block)
    phi, g1, g2 = e[:n, :n], e[:n, n], e[:n, n + 1]
    return phi, g1 - g2, g2


#: Samples per chunk of a block, so the recursions' outputs and their stacked lags (28 x 4096 doubles, ~1 MB)
#: stay in cache (measured: 4096 is ~1.5x faster than 16384 or than one pass over 1M samples).
_CHUNK = 4096


class _Modal:
    """Eigen-decomposition ``A = V diag(lambda) V^-1`` for the vectorised block recursion.

    A real A has real eigenvalues and complex-conjugate pairs; only one member of each pair is integrated
    (the other is its conjugate), and a pair's real and imaginary parts are FIR combinations of one real
    all-pole second-order recursion, so a block costs one real ``lfilter`` per mode (pair or real) and
    three real matrix products for the outputs. ``ok`` is False when A is (numerically)
    not diagonalisable; blocks then use a plain state loop.
    """

    def __init__(self, ss: StateSpace) -> None:
        eigenvalues, vectors = np.linalg.eig(ss.A)
        self.ok = bool(np.linalg.cond(vectors) < 1e8)
        self.eigenvalues = eigenvalues
        self.vectors = vectors
        self.inverse = np.linalg.inv(vectors) if self.ok else None
        self.c_v = ss.C @ vectors  # (p, n): outputs from modal coordinates
        if not self.ok:
            return
        scale = np.abs(eigenvalues).max()
        imag = eigenvalues.imag
        self.real = np.flatnonzero(np.abs(imag) <= 1e-9 * scale)
        self.pairs = np.flatnonzero(imag > 1e-9 * scale)  # one of each conjugate pair
        partners = np.flatnonzero(imag < -1e-9 * scale)
        if len(partners) != len(self.pairs):
            self.ok = False
            return
        # Output matrix acting on the real block state [Re xi_pairs, Im xi_pairs, xi_real]:
        # y = sum_pairs 2 Re(c xi) + sum_real c xi = 2 Re(c) Re(xi) - 2 Im(c) Im(xi) + c_r xi_r.
        cp = self.c_v[:, self.pairs]
        self.c_real = np.hstack([2 * cp.real, -2 * cp.imag, self.c_v[:, self.real].real])

    def full(self, xi_pairs: np.ndarray, xi_real: np.ndarray) -> np.ndarray:
        """Physical state x (n,) from the last modal values of the representatives."""
        xi = np.zeros(len(self.eigenvalues), dtype=complex)
        xi[self.real] = xi_real
        xi[self.pairs] = xi_pairs
        partners = np.flatnonzero(self.eigenvalues.imag < -1e-9 * np.abs(self.eigenvalues).max())
        # the partner of a pair member is the eigenvalue nearest its conjugate
        for k, i in enumerate(self.pairs):
            j = partners[np.argmin(np.abs(self.eigenvalues[partners] - np.conj(self.eigenvalues[i])))]
            xi[j] = np.conj(xi_pairs[k])
        return (self.vectors @ xi).real


class StreamingIntegrator:
    """Integrates a state space sample by sample or block by block, keeping its state.

    Outputs per sample are the rows of ``ss.C``: acceleration (m/s^2), velocity (m/s) and displacement
    (m) of every free segment (see :class:`~.statespace.StateSpace`).

    Parameters
    ----------
    ss : StateSpace
    max_gap_s : float
        An interval longer than this restarts the integration from rest at the new sample
        (counted in :attr:`restarts`); the response to a signal nobody saw cannot be known.
    cache_size : int
        Number of distinct intervals whose discretisation is kept.
    """

    def __init__(self, ss: StateSpace, max_gap_s: float = 0.1, cache_size: int = 64) -> None:
        if not (np.isfinite(max_gap_s) and max_gap_s > 0):
            raise InputError(f"max_gap_s = {max_gap_s!r} must be finite and > 0")
        self.max_gap_ns = int(round(max_gap_s * NS_PER_S))
        self.cache_size = int(cache_size)
        self.restarts = 0
        self._x: np.ndarray | None = None
        self._u = 0.0
        self._t_ns: int | None = None
        self._u2: float | None = None  # the sample before the previous one, and its interval
        self._h2_ns = 0
        self._set_ss(ss)

    # -- model -----------------------------------------------------------------------------
    def _set_ss(self, ss: StateSpace) -> None:
        self.ss = ss
        self._cache: OrderedDict[int, Discrete] = OrderedDict()
        self._modal: _Modal | None = None
        m = len(ss.segments)
        self._vel = slice(m, 2 * m)
        self._disp = slice(2 * m, 3 * m)

    def set_model(self, ss: StateSpace) -> None:
        """Switch to another model between two samples, keeping the physical state.

        Positions and velocities of the segments carry over; for displacement input the internal
        state is re-expressed for the new model's base damping.

        Raises
        ------
        InputError
            If the new model has other segments or another input kind.
        """
        if ss.segments != self.ss.segments or ss.input_kind != self.ss.input_kind:
            raise InputError(
                f"a model switch must keep the segments and input kind "
                f"({self.ss.segments}, {self.ss.input_kind}), got ({ss.segments}, {ss.input_kind})"
            )
        if self._x is None:
            self._set_ss(ss)
            return
        positions, velocities = self.physical_state()
        self._set_ss(ss)
        self._x = self._from_physical(positions, velocities, self._u)

    def physical_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Displacements (m) and velocities (m/s) of the free segments, each shape (m,).

        Relative to the input point for acceleration input, absolute for displacement input.
        """
        if self._x is None:
            m = len(self.ss.segments)
            return np.zeros(m), np.zeros(m)
        out = self.ss.C @ self._x + self.ss.D * self._u
        return out[self._disp].copy(), out[self._vel].copy()

    def _from_physical(self, positions: np.ndarray, velocities: np.ndarray, u: float) -> np.ndarray:
        # C_disp = [I 0], C_vel = [0 I] with D_vel = the base-damper term: invert them.
        return np.concatenate([positions, velocities - self.ss.D[self._vel] * u])

    def _rest(self, u: float) -> np.ndarray:
        """State at rest under input ``u``: for displacement input the static position z = 1 u."""
        m = len(self.ss.segments)
        if self.ss.input_kind == "displacement":
            return self._from_physical(np.full(m, u), np.zeros(m), u)
        return np.zeros(2 * m)

    def reset(self) -> None:
        """Forget the state; the next sample starts from rest."""
        self._x = None
        self._t_ns = None
        self._u2 = None

    @property
    def last_stamp_ns(self) -> int | None:
        """Stamp of the last accepted sample (ns), None before the first."""
        return self._t_ns

    # -- discretisation --------------------------------------------------------------------
    def discrete(self, dt_ns: int) -> Discrete:
        """The cached FOH discretisation for an interval of ``dt_ns`` nanoseconds."""
        found = self._cache.get(dt_ns)
        if found is not None:
            self._cache.move_to_end(dt_ns)
            return found
        phi, g0, g1 = discretize_foh(self.ss.A, self.ss.B, dt_ns / NS_PER_S)
        found = Discrete(dt_ns, phi, g0, g1)
        self._cache[dt_ns] = found
        if len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
        return found

    # -- stepping --------------------------------------------------------------------------
    def _check_stamp(self, t_ns: int) -> int | None:
        if self._t_ns is None:
            return None
        dt_ns = t_ns - self._t_ns
        if dt_ns <= 0:
            raise InputError(f"stamp {t_ns} ns is not after the previous sample's {self._t_ns} ns")
        return dt_ns

    def step(self, t_ns: int, u: float) -> np.ndarray:
        """Advance to the sample ``u`` at stamp ``t_ns`` and return its outputs, shape (p,).

        Raises
        ------
        InputError
            If ``u`` is not finite or ``t_ns`` is not after the previous stamp; the state is untouched.
        """
        if not np.isfinite(u):
            raise InputError(f"sample {u!r} is not finite")
        dt_ns = self._check_stamp(t_ns)
        udot = 0.0
        if dt_ns is None or dt_ns > self.max_gap_ns or self._x is None:
            if dt_ns is not None:
                self.restarts += 1
            x = self._rest(u)
            self._u2 = None
        else:
            d = self.discrete(dt_ns)
            x = d.Phi @ self._x + d.G0 * self._u + d.G1 * u
            udot = self._derivative(u, dt_ns)
            self._u2, self._h2_ns = self._u, dt_ns
        self._x, self._u, self._t_ns = x, float(u), int(t_ns)
        return self.ss.C @ x + self.ss.D * u + self.ss.Ddot * udot

    def _derivative(self, u: float, h1_ns: int) -> float:
        """du/dt at the new sample: three-point backward difference (two-point after a restart)."""
        h1 = h1_ns / NS_PER_S
        if self._u2 is None:
            return (u - self._u) / h1
        h2 = self._h2_ns / NS_PER_S
        return (u * (2 * h1 + h2) / (h1 * (h1 + h2)) - self._u * (h1 + h2) / (h1 * h2)
                + self._u2 * h1 / (h2 * (h1 + h2)))

    def step_block(self, t0_ns: int, dt_ns: int, u: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Advance over equally spaced samples ``u[k]`` at ``t0_ns + k dt_ns``; vectorised.

        Parameters
        ----------
        t0_ns : int
            Stamp of ``u[0]`` (ns); it follows the previous sample like any sample in :meth:`step`.
        dt_ns : int
            Spacing (ns, > 0).
        u : ndarray, shape (N,)
        rows : array of int, optional
            Only these outputs (indices into the rows of ``ss.C``), e.g. the accelerations; default all.

        Returns
        -------
        ndarray, shape (N, p) or (N, len(rows))

        Raises
        ------
        InputError
            On a non-finite sample, a bad spacing or a stamp not after the previous one (nothing changes).
        """
        u = np.asarray(u, dtype=float)
        if u.ndim != 1 or u.size == 0:
            raise InputError(f"a block must be a non-empty 1-D array, got shape {u.shape}")
        if not np.all(np.isfinite(u)):
            raise InputError(f"block holds {int(np.count_nonzero(~np.isfinite(u)))} non-finite samples")
        if dt_ns <= 0:
            raise InputError(f"block spacing {dt_ns} ns must be > 0")
        rows = np.arange(self.ss.C.shape[0]) if rows is None else np.asarray(rows, dtype=int)
        gap_ns = self._check_stamp(t0_ns)
        if gap_ns is None or gap_ns > self.max_gap_ns or self._x is None:
            if gap_ns is not None:
                self.restarts += 1
            x0, u_prev = self._rest(float(u[0])), float(u[0])
            self._x, self._u, self._u2 = x0, u_prev, None
            outputs = np.empty((u.size, rows.size))
            outputs[0] = (self.ss.C @ x0 + self.ss.D * u[0])[rows]
            if u.size > 1:
                self._advance(x0, u_prev, u[1:], dt_ns, rows, outputs[1:])
        elif gap_ns == dt_ns:
            outputs = self._advance(self._x, self._u, u, dt_ns, rows)
        else:
            head = self.step(t0_ns, float(u[0]))[rows]
            outputs = np.empty((u.size, rows.size))
            outputs[0] = head
            if u.size > 1:
                self._advance(self._x, self._u, u[1:], dt_ns, rows, outputs[1:])
        self._t_ns = int(t0_ns + (u.size - 1) * dt_ns)
        return outputs

    def _advance(self, x0: np.ndarray, u_prev: float, u: np.ndarray, dt_ns: int, rows: np.ndarray,
                 out: np.ndarray | None = None) -> np.ndarray:
        """Outputs (N, len(rows)) for samples ``u`` following state ``x0`` / input ``u_prev`` at spacing ``dt_ns``,
        written into ``out`` if given; sets the state."""
        d = self.discrete(dt_ns)
        if self._modal is None:
            self._modal = _Modal(self.ss)
        modal = self._modal
        udot = self._block_derivative(u_prev, u, dt_ns)
        if modal.ok:
            outputs = self._advance_modal(modal, d, x0, u_prev, u, dt_ns, rows, out)
        else:
            previous = np.concatenate([[u_prev], u[:-1]])
            drive = np.outer(previous, d.G0) + np.outer(u, d.G1)
            states = np.empty_like(drive)
            x = x0
            for k in range(len(u)):
                x = d.Phi @ x + drive[k]
                states[k] = x
            self._x = states[-1].copy()
            outputs = states @ self.ss.C[rows].T
            if out is not None:
                out[:] = outputs
                outputs = out
        self._u2, self._h2_ns = (float(u[-2]) if u.size > 1 else u_prev), dt_ns
        self._u = float(u[-1])
        for gain, signal in ((self.ss.D[rows], u), (self.ss.Ddot[rows], udot)):
            columns = np.flatnonzero(gain)
            if columns.size:
                outputs[:, columns] += signal[:, None] * gain[columns]
        return outputs

    def _advance_modal(self, modal: _Modal, d: Discrete, x0: np.ndarray, u_prev: float, u: np.ndarray,
                       dt_ns: int, rows: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Block outputs ``C x`` (N, p) in modal coordinates; sets ``self._x`` to the last state.

        Mode i: ``xi[k] = p_i xi[k-1] + b0_i u[k-1] + b1_i u[k]``. Its response is the forced part from zero
        state (an IIR filter of u) plus the free part ``p_i^(k+1) xi0'`` with ``xi0' = xi0 + b0_i u_prev / p_i``
        (the previous input folded into the state), evaluated only while ``|p_i|^(k+1)`` is above rounding.
        """
        phi = np.exp(modal.eigenvalues * dt_ns / NS_PER_S)
        xi0 = modal.inverse @ x0
        b0, b1 = modal.inverse @ d.G0, modal.inverse @ d.G1
        start = xi0 + b0 * u_prev / phi
        n = u.size
        weights = modal.c_real[rows]  # (p, 2 npairs + nreal): [Re xi_pairs, Im xi_pairs, xi_real]
        count = len(modal.pairs)
        w_re, w_im, w_real = weights[:, :count], weights[:, count:2 * count], weights[:, 2 * count:]
        # Pair i: (c1 + c0 z^-1) / (1 - p z^-1) = (c1 + (c0 - c1 conj p) z^-1 - c0 conj p z^-2) / |1 - p z^-1|^2.
        # One real all-pole recursion r_i = u / |1 - p z^-1|^2 per pair; Re and Im of the mode are FIR
        # combinations (lags 0-2) of r_i, folded into the output weights: y = sum_lag W_lag r[k - lag].
        # Real modes are one first-order recursion each, weighted at lag 0. The block is worked through in
        # chunks that stay in cache, the recursions' states (lfilter zi) carried from chunk to chunk.
        nreal = len(modal.real)
        lag_w = np.zeros((3, weights.shape[0], count + nreal))
        nums = np.empty((count, 3), dtype=complex)
        dens = []
        for k, i in enumerate(modal.pairs):
            p, c0, c1 = phi[i], b0[i], b1[i]
            nums[k] = [c1, c0 - c1 * np.conj(p), -c0 * np.conj(p)]
            dens.append(np.array([1.0, -2 * p.real, abs(p) ** 2]))
            for lag in range(3):
                lag_w[lag, :, k] = w_re[:, k] * nums[k, lag].real + w_im[:, k] * nums[k, lag].imag
        reals = [(np.array([b1[i].real, b0[i].real]), np.array([1.0, -phi[i].real])) for i in modal.real]
        for k in range(nreal):
            lag_w[0, :, count + k] = w_real[:, k]
        zi = np.zeros((count, 2))
        zr = np.zeros((nreal, 1))
        outputs = np.empty((n, weights.shape[0])) if out is None else out
        chunk = _CHUNK
        # rec: two leading columns r[k-2], r[k-1] before the chunk; stacked: the lag-1 and lag-2 views of the
        # pairs' rows, so one matrix product per chunk gives the outputs.
        width = min(n, chunk) + 2
        rec = np.zeros((count + nreal, width))
        stacked_w = np.hstack([lag_w[0], lag_w[1, :, :count], lag_w[2, :, :count]]).T.copy()  # (m_rows, p)
        stacked = np.empty((count + nreal + 2 * count, width - 2))
        m_prev = 0
        for lo in range(0, n, chunk):
            uc = u[lo:lo + chunk]
            m = uc.size
            if lo:
                rec[:count, :2] = rec[:count, m_prev:m_prev + 2]
            for k in range(count):
                rec[k, 2:m + 2], zi[k] = scipy.signal.lfilter([1.0], dens[k], uc, zi=zi[k])
            for k, (num, den) in enumerate(reals):
                rec[count + k, 2:m + 2], zr[k] = scipy.signal.lfilter(num, den, uc, zi=zr[k])
            block = stacked[:, :m]
            block[:count + nreal] = rec[:, 2:m + 2]
            block[count + nreal:2 * count + nreal] = rec[:count, 1:m + 1]
            block[2 * count + nreal:] = rec[:count, :m]
            np.matmul(block.T, stacked_w, out=outputs[lo:lo + m])
            m_prev = m
        last = np.zeros(count, dtype=complex)
        for k, i in enumerate(modal.pairs):
            tail = rec[k, m_prev + 1:m_prev - 2:-1]  # r[N-1], r[N-2], r[N-3] (zeros before the block)
            last[k] = np.dot(nums[k], tail) + self._free(outputs, w_re[:, k], w_im[:, k], phi[i], start[i])
        real_last = np.empty(nreal)
        for k, i in enumerate(modal.real):
            free = self._free(outputs, w_real[:, k], None, phi[i].real, start[i].real)
            real_last[k] = rec[count + k, m_prev + 1] + free.real
        self._x = modal.full(last, real_last)
        return outputs

    @staticmethod
    def _free(outputs: np.ndarray, w_re: np.ndarray, w_im: np.ndarray | None, p: complex, xi0: complex) -> complex:
        """Add the free response ``p^(k+1) xi0`` of one mode to ``outputs`` (N, p) through its output weights
        (``w_re`` on the real part, ``w_im`` on the imaginary part); returns its value at the last sample.

        It is evaluated only while ``|p|^(k+1) |xi0|`` is above 1e-18 of ``|xi0|``, i.e. for
        ``log(1e-18) / log|p|`` samples.
        """
        n = outputs.shape[0]
        if xi0 == 0:
            return 0j
        magnitude = abs(p)
        k = n if magnitude >= 1.0 else min(n, int(np.ceil(-41.5 / np.log(magnitude))) + 1)
        powers = p ** np.arange(1, k + 1) * xi0
        outputs[:k] += np.outer(powers.real, w_re)
        if w_im is not None:
            outputs[:k] += np.outer(powers.imag, w_im)
        return complex(powers[-1]) if k == n else 0j

    def _block_derivative(self, u_prev: float, u: np.ndarray, dt_ns: int) -> np.ndarray:
        """du/dt at every sample of a block (see :meth:`_derivative`), vectorised; shape (N,)."""
        if not np.any(self.ss.Ddot):
            return np.zeros(u.size)
        first = self._derivative(float(u[0]), dt_ns)
        if u.size == 1:
            return np.array([first])
        h = dt_ns / NS_PER_S
        previous = np.concatenate([[u_prev], u[:-1]])
        before = np.concatenate([[u_prev], previous[:-1]])
        rest = (3 * u[1:] - 4 * previous[1:] + before[1:]) / (2 * h)
        return np.concatenate([[first], rest])
