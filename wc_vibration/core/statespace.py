"""Continuous state-space forms of the model for base (ground) or frame input.

Two input kinds, both exact (nothing differentiates or integrates the input numerically):

``acceleration``
    Relative coordinates y = z - z_base give ``M y'' + C y' + K y = -M 1 a_base`` exactly, because
    ``K 1`` and ``C 1`` are the springs and dampers to the base. State ``x = [y, y']`` (16 or 10).
    Absolute accelerations are ``-M^-1 (K y + C y')``; velocities and displacements are relative to
    the input point (absolute ones would need the integrated input, which drifts).
``displacement``
    Absolute coordinates with ``p = z' - M^-1 (C 1) z_base`` so that no input derivative enters the
    state. Displacements and velocities are absolute. The acceleration of a segment joined to the
    base by a damper (the tires for ground input, the seat for frame input) contains
    ``M^-1 (C 1) dz_base/dt``: :attr:`StateSpace.Ddot` carries that term.

Point ``ground`` is the full 8-DOF model; point ``frame`` prescribes z3 and keeps masses 4-8.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ModelError
from .model import SEGMENTS, ModelParameters, assemble

POINTS: tuple[str, ...] = ("ground", "frame")
INPUT_KINDS: tuple[str, ...] = ("acceleration", "displacement")
QUANTITIES: tuple[str, ...] = ("acceleration", "velocity", "displacement")
#: Index of the first free segment for each input point.
_FIRST_FREE = {"ground": 0, "frame": SEGMENTS.index("seat")}


@dataclass(frozen=True)
class StateSpace:
    """``x' = A x + B u``, ``y = C x + D u + Ddot u'`` with a scalar input u.

    Attributes
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n,)
    C : ndarray, shape (p, n)
    D : ndarray, shape (p,)
    Ddot : ndarray, shape (p,)
        Feed-through of the input's time derivative (non-zero only for displacement input).
    segments : tuple of str
        The free segments; outputs are ``[acceleration of each, velocity of each, displacement of each]``
        so ``p = 3 * len(segments)``. Units: m/s^2, m/s, m.
    point, input_kind : str
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Ddot: np.ndarray
    segments: tuple[str, ...]
    point: str
    input_kind: str

    @property
    def n_states(self) -> int:
        """Number of states n."""
        return self.A.shape[0]

    def frequency_response(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Complex ``C (jwI - A)^-1 B + D + jw Ddot``, shape (nf, p), per unit input amplitude."""
        return statespace_frequency_response(self.A, self.B, self.C, self.D, self.Ddot, freqs_hz)

    def output_index(self, quantity: str, segment: str) -> int:
        """Row of C for ``quantity`` (one of :data:`QUANTITIES`) of ``segment``."""
        return QUANTITIES.index(quantity) * len(self.segments) + self.segments.index(segment)


def statespace_frequency_response(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, ddot: np.ndarray, freqs_hz: np.ndarray
) -> np.ndarray:
    """Frequency response of ``x' = A x + B u, y = C x + D u + Ddot u'``, vectorised over frequency.

    Parameters
    ----------
    a (n, n), b (n,), c (p, n), d (p,), ddot (p,) : ndarray
    freqs_hz : array_like, shape (nf,)

    Returns
    -------
    ndarray, complex, shape (nf, p)
    """
    jw = 2j * np.pi * np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    n = a.shape[0]
    resolvent = jw[:, None, None] * np.eye(n) - a
    x = np.linalg.solve(resolvent, np.broadcast_to(b[:, None], (len(jw), n, 1)))[..., 0]
    return x @ c.T + d[None, :] + jw[:, None] * ddot[None, :]


def check_square(name: str, matrix: np.ndarray, n: int) -> np.ndarray:
    """Return ``matrix`` as float array after checking it is (n, n); ModelError names expected vs got."""
    array = np.asarray(matrix, dtype=float)
    if array.shape != (n, n):
        raise ModelError(f"{name} must have shape ({n}, {n}), got {array.shape}")
    return array


def base_excited(
    mass: np.ndarray, damping: np.ndarray, stiffness: np.ndarray, input_kind: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """State space of a chain whose only external excitation is a moving base.

    Parameters
    ----------
    mass, damping, stiffness : ndarray, shape (m, m)
        Matrices of the free masses with the base held at rest; the base springs and dampers are
        ``stiffness @ 1`` and ``damping @ 1``.
    input_kind : {"acceleration", "displacement"}

    Returns
    -------
    A (2m, 2m), B (2m,), C (3m, 2m), D (3m,), Ddot (3m,)
        Outputs ordered acceleration, velocity, displacement of every mass.
    """
    m = mass.shape[0]
    mass = check_square("M", mass, m)
    damping = check_square("C", damping, m)
    stiffness = check_square("K", stiffness, m)
    if input_kind not in INPUT_KINDS:
        raise ModelError(f"input kind {input_kind!r} unknown; valid: {', '.join(INPUT_KINDS)}")
    minv = np.linalg.inv(mass)
    eye, zero = np.eye(m), np.zeros((m, m))
    a = np.block([[zero, eye], [-minv @ stiffness, -minv @ damping]])
    acc_rows = np.hstack([-minv @ stiffness, -minv @ damping])
    c = np.vstack([acc_rows, np.hstack([zero, eye]), np.hstack([eye, zero])])
    d = np.zeros(3 * m)
    ddot = np.zeros(3 * m)
    if input_kind == "acceleration":
        b = np.concatenate([np.zeros(m), -np.ones(m)])
        return a, b, c, d, ddot
    g = minv @ (damping @ np.ones(m))
    fk = stiffness @ np.ones(m)
    b = np.concatenate([g, minv @ (fk - damping @ g)])
    # z'' = -M^-1 (K z + C p) + M^-1 (fk - C g) u + g u'  and  z' = p + g u.
    d[:m] = minv @ (fk - damping @ g)
    ddot[:m] = g
    d[m : 2 * m] = g
    return a, b, c, d, ddot


def model_statespace(params: ModelParameters, point: str = "ground", input_kind: str = "acceleration") -> StateSpace:
    """State space of the 8-DOF model driven at ``point`` by ``input_kind``.

    Parameters
    ----------
    params : ModelParameters
    point : {"ground", "frame"}
        ``ground``: all 8 masses, input at the tire contact. ``frame``: z3 prescribed, masses 4-8.
    input_kind : {"acceleration", "displacement"}
        Input in m/s^2 or m.
    """
    if point not in POINTS:
        raise ModelError(f"input point {point!r} unknown; valid: {', '.join(POINTS)}")
    first = _FIRST_FREE[point]
    mass, damping, stiffness = assemble(params)
    free = slice(first, None)
    a, b, c, d, ddot = base_excited(mass[free, free], damping[free, free], stiffness[free, free], input_kind)
    return StateSpace(a, b, c, d, ddot, SEGMENTS[first:], point, input_kind)


#: Largest condition number of the static stiffness matrix accepted by :func:`checked_statespace`.
MAX_STIFFNESS_CONDITION = 1e12


def checked_statespace(params: ModelParameters, point: str = "ground",
                       input_kind: str = "acceleration") -> StateSpace:
    """:func:`model_statespace`, refused unless the model is one a live integrator can run.

    Checks that M, C, K and the state-space matrices are finite, that the static stiffness of the free
    masses is non-singular (condition number below :data:`MAX_STIFFNESS_CONDITION`) and that every pole
    has a negative real part. Values inside the bounds of ``config/model.yaml`` pass; the check is the
    last line of defence for whatever a caller assembles.

    Raises
    ------
    ModelError
        Naming the check that failed and the offending figure.
    """
    mass, damping, stiffness = assemble(params)
    if not all(np.all(np.isfinite(m)) for m in (mass, damping, stiffness)):
        raise ModelError("the assembled M, C, K are not finite")
    first = _FIRST_FREE.get(point, 0)
    cond = float(np.linalg.cond(stiffness[first:, first:]))
    if not np.isfinite(cond) or cond > MAX_STIFFNESS_CONDITION:
        raise ModelError(f"the static stiffness matrix is singular (condition number {cond:.3g} > "
                         f"{MAX_STIFFNESS_CONDITION:.0e})")
    ss = model_statespace(params, point, input_kind)
    if not all(np.all(np.isfinite(m)) for m in (ss.A, ss.B, ss.C, ss.D, ss.Ddot)):
        raise ModelError("the state-space matrices are not finite")
    worst = float(np.max(np.linalg.eigvals(ss.A).real))
    if not worst < 0.0:
        raise ModelError(f"the model is not stable: a pole has real part {worst:.3g} 1/s (must be < 0)")
    return ss

