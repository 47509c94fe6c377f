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

One module of ~440 lines: the per-sample and the block integrator share the discretisation and its cache, and
are held equal to each other (to ~1e-12) by the tests.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from .errors import InputError
from .records import finite_record
from .statespace import StateSpace

from .units import NS_PER_S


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


#: Samples per block of the vectorised path (measured: 64 and 128 are fastest for 1M samples, 8 outputs).
_BLOCK = 64


class _Modal:
    """Eigen-decomposition ``A = V diag(lambda) V^-1`` for the vectorised block recursion.

    A real A has real eigenvalues and complex-conjugate pairs; only one member of each pair is integrated
    (the other is its conjugate; the output weight of the one kept doubles). See
    :meth:`StreamingIntegrator._advance_modal`. ``ok`` is False when A is (numerically) not diagonalisable;
    blocks then use a plain state loop.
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
        self._plans: dict = {}  # block matrices per (spacing, outputs), see _block_plan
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
        u = finite_record(u, "block", min_samples=1)
        if dt_ns <= 0:
            raise InputError(f"block spacing {dt_ns} ns must be > 0")
        rows = np.arange(self.ss.C.shape[0]) if rows is None else np.asarray(rows, dtype=int)
        gap_ns = self._check_stamp(t0_ns)
        if gap_ns is None or gap_ns > self.max_gap_ns or self._x is None:
            if gap_ns is not None:
                self.restarts += 1
            x0, u_prev = self._rest(float(u[0])), float(u[0])
            self._x, self._u, self._u2 = x0, u_prev, None
            outputs = self._advance(x0, u_prev, u, dt_ns, rows, at_first=True)  # row 0: C x0 + D u[0]
        elif gap_ns == dt_ns:
            outputs = self._advance(self._x, self._u, u, dt_ns, rows)
        else:
            head = self.step(t0_ns, float(u[0]))[rows]
            outputs = np.empty((u.size, rows.size))
            outputs[0] = head
            if u.size > 1:
                outputs[1:] = self._advance(self._x, self._u, u[1:], dt_ns, rows)
        self._t_ns = int(t0_ns + (u.size - 1) * dt_ns)
        return outputs

    def _advance(self, x0: np.ndarray, u_prev: float, u: np.ndarray, dt_ns: int, rows: np.ndarray,
                 at_first: bool = False) -> np.ndarray:
        """Outputs (N, len(rows)) for samples ``u`` following state ``x0`` / input ``u_prev`` at spacing
        ``dt_ns`` (``at_first``: ``x0`` is the state at ``u[0]`` itself); sets the state."""
        d = self.discrete(dt_ns)
        if self._modal is None:
            self._modal = _Modal(self.ss)
        modal = self._modal
        udot = self._block_derivative(u_prev, u, dt_ns)
        if modal.ok:
            outputs = self._advance_modal(modal, d, x0, u_prev, u, dt_ns, rows, at_first)  # D u included
            feedthrough = ((self.ss.Ddot[rows], udot),)
        else:
            feedthrough = ((self.ss.D[rows], u), (self.ss.Ddot[rows], udot))
            previous = np.concatenate([[u_prev], u[:-1]])
            drive = np.outer(previous, d.G0) + np.outer(u, d.G1)
            states = np.empty_like(drive)
            x = x0
            for k in range(len(u)):
                x = x0 if at_first and k == 0 else d.Phi @ x + drive[k]
                states[k] = x
            self._x = states[-1].copy()
            outputs = states @ self.ss.C[rows].T
        self._u2, self._h2_ns = (float(u[-2]) if u.size > 1 else u_prev), dt_ns
        self._u = float(u[-1])
        for gain, signal in feedthrough:
            if signal is None:
                continue
            columns = np.flatnonzero(gain)
            if columns.size:
                outputs[:, columns] += signal[:, None] * gain[columns]
        return outputs

    def _block_plan(self, modal: _Modal, d: Discrete, dt_ns: int, rows: np.ndarray) -> dict:
        """The matrices of :meth:`_advance_modal` for one spacing and output selection (cached)."""
        key = (dt_ns, rows.tobytes())
        plan = self._plans.get(key)
        if plan is not None:
            return plan
        L = _BLOCK
        modes = np.concatenate([modal.pairs, modal.real])
        p = np.exp(modal.eigenvalues[modes] * dt_ns / NS_PER_S)
        b0, b1 = (modal.inverse @ d.G0)[modes], (modal.inverse @ d.G1)[modes]
        w = modal.c_v[np.ix_(rows, modes)].copy()  # y = sum over modes of Re(w xi); a pair counts twice
        w[:, :len(modal.pairs)] *= 2.0
        n_out, nm = len(rows), len(modes)
        lag = np.arange(L)
        # g[k]: a mode's zero-state response k samples after a unit input sample
        g = np.where(lag[:, None] == 0, b1[None, :], p[None, :] ** (np.maximum(lag, 1) - 1)[:, None] * (p * b1 + b0))
        response = (g @ w.T).real  # (lag, output)
        toeplitz = np.zeros((L, L, n_out))  # [input i, output sample j, output o] = response[j - i, o]
        for k in range(L):
            toeplitz[np.arange(L - k), np.arange(k, L), :] = response[k]
        toeplitz[np.arange(L), np.arange(L), :] += self.ss.D[rows]  # the direct feed-through, D u
        free = (w[None, :, :] * (p[None, :] ** np.arange(1, L + 1)[:, None])[:, None, :]).reshape(L * n_out, nm)
        plan = {"modes": modes, "p": p, "b0": b0, "g": g, "pL": p ** L,
                "B": np.vstack([toeplitz.reshape(L, L * n_out), free.real.T, -free.imag.T]),
                "G": np.hstack([g[::-1].real, g[::-1].imag])}
        if len(self._plans) >= self.cache_size:
            self._plans.pop(next(iter(self._plans)))
        self._plans[key] = plan
        return plan

    def _advance_modal(self, modal: _Modal, d: Discrete, x0: np.ndarray, u_prev: float, u: np.ndarray,
                       dt_ns: int, rows: np.ndarray, at_first: bool = False) -> np.ndarray:
        """Block outputs ``C x + D u`` (N, len(rows)) in modal coordinates; sets ``self._x`` to the last state.

        Mode m: ``xi[n] = p xi[n-1] + b0 u[n-1] + b1 u[n]``. The samples are cut into blocks of L; with the
        state folded before block k, ``S_k = xi[kL-1] + b0 u[kL-1] / p``, a sample inside it is
        ``xi[kL+j] = p^(j+1) S_k + sum_(i<=j) g[j-i] u[kL+i]`` and ``S_(k+1) = p^L S_k + F_k``. So the
        outputs of every block are one matrix product, ``[u block, Re S_k, Im S_k] @ B`` (B: the outputs'
        L x L Toeplitz impulse responses stacked on the free responses), and the only recursion left is
        over the N/L block states, one ``lfilter`` per mode. Exact (no truncation), in real arithmetic.
        """
        plan = self._block_plan(modal, d, dt_ns, rows)
        L, p, b0, pL, nm = _BLOCK, plan["p"], plan["b0"], plan["pL"], len(plan["modes"])
        n = u.size
        blocks = -(-n // L)
        a = np.empty((blocks, L + 2 * nm))  # [u block (zero-padded at the end), Re S, Im S]
        whole = (n // L) * L
        a[: n // L, :L] = u[:whole].reshape(-1, L)
        if whole < n:
            a[-1, :L] = 0.0
            a[-1, : n - whole] = u[whole:]
        ublocks = a[:, :L]
        fg = ublocks @ plan["G"]
        forcing = np.empty((blocks, nm), dtype=complex)
        forcing.real = fg[:, :nm]
        forcing.imag = fg[:, nm:]
        forcing += (b0 / p)[None, :] * ublocks[:, -1:]
        xi0 = (modal.inverse @ x0)[plan["modes"]]
        # folded state before the first sample; at_first: chosen so that the first sample's state is xi0
        start = (xi0 - plan["g"][0] * u[0]) / p if at_first else xi0 + b0 * u_prev / p
        states = np.empty((blocks, nm), dtype=complex)
        states[0] = start
        if blocks > 1:
            for m in range(nm):
                states[1:, m] = scipy.signal.lfilter([1.0], [1.0, -pL[m]], forcing[:-1, m], zi=[pL[m] * start[m]])[0]
        a[:, L:L + nm] = states.real
        a[:, L + nm:] = states.imag
        outputs = (a @ plan["B"]).reshape(blocks * L, len(rows))[:n]
        k, j = divmod(n - 1, L)
        last = p ** (j + 1) * states[k] + (plan["g"][:j + 1][::-1] * ublocks[k, :j + 1, None]).sum(axis=0)
        npairs = len(modal.pairs)
        self._x = modal.full(last[:npairs], last[npairs:].real)
        return outputs

    def _block_derivative(self, u_prev: float, u: np.ndarray, dt_ns: int) -> np.ndarray | None:
        """du/dt at every sample of a block (see :meth:`_derivative`), vectorised; shape (N,); None when no
        output needs it."""
        if not np.any(self.ss.Ddot):
            return None
        first = self._derivative(float(u[0]), dt_ns)
        if u.size == 1:
            return np.array([first])
        h = dt_ns / NS_PER_S
        previous = np.concatenate([[u_prev], u[:-1]])
        before = np.concatenate([[u_prev], previous[:-1]])
        rest = (3 * u[1:] - 4 * previous[1:] + before[1:]) / (2 * h)
        return np.concatenate([[first], rest])
