"""Designed gains for the linear law (``linear_gain: designed``): LQR with a prescribed degree
of stability, on the model scaled to the tether.

Why not the paper's poles. Every equilibrium has two lightly unstable oscillatory pairs,
+-sigma + i w1 and +-sigma + i w2 (sigma ~ 1e-5..3e-4 1/s, w1 up to 1.4e-2 rad/s near
vertical, Eq. 29). Putting all four poles on the real axis at -1e-3 .. -2.5e-3 1/s (the
paper's choice) means moving fast oscillatory modes a long way, which takes a large gain;
a large gain asks for Res < Res_i a few metres from the equilibrium (Figs. 5-6 of the
report). A gain that only adds damping to the modes the system already has is much smaller.

Procedure (a deterministic function of the equilibrium, so ``edt simulate``, a campaign case
and the ROS controller node get the same gain):

1. scale the linearization (Eq. 29): time by the orbital rate w, positions by the tether
   length L, velocities by L w, the resistance by the equilibrium's Res*, so that
   z' = A_s z + b_s u with dimensionless z and u = delta Res / Res*;
2. LQR of (A_s + a I, b_s) with Q = I, R = rho: the closed-loop poles of the true system
   then all have Re < -a w (Anderson & Moore's prescribed degree of stability);
3. K = K_s S^-1 Res* in ohm per m and per m/s.

The constants ``a`` = :data:`DEGREE_OF_STABILITY` and ``rho`` = :data:`CONTROL_WEIGHT` were
picked by a search over a in {0.1, 0.2, 0.4, 0.8} x rho in {0.01, 1, 100}, each candidate
scored on attraction probes of the linear law (the rings of :mod:`edt_tether.control.scheduled`,
on the batch engine) at Res_u = 10, 120 and 300 ohm in both quadrants, with the actuator's range
respected (Res_u >= 0 every step); score = sum of log10(1 + verified radius / 1 m).
``edt reproduce`` runs the search again and reports its table (docs/reproduction/REPORT.md,
"Designed gain: the search behind its constants"), so a change of the model that moves the
optimum shows there. A solve costs about a millisecond (scipy's Riccati solver);
it is cached per equilibrium.
"""

from __future__ import annotations

import functools

import numpy as np

from edt_tether.model.equilibria import Equilibrium
from edt_tether.model.errors import ParameterError

#: Prescribed degree of stability a of step 2, in units of the orbital rate w.
DEGREE_OF_STABILITY = 0.1
#: Control weight rho of step 2 (the state weight is the identity of the scaled model).
CONTROL_WEIGHT = 1.0


def scaling(equilibrium: Equilibrium) -> tuple[np.ndarray, float, float]:
    """(S, w, Res*): state scale diag(L, L w, L, L w), orbital rate (rad/s), input scale (ohm)."""
    params = equilibrium.params
    omega = params.orbital_rate_rad_s
    length = params.tether_length_m
    return np.diag([length, length * omega, length, length * omega]), omega, equilibrium.res_total_ohm


def lqr_gain(equilibrium: Equilibrium, degree_of_stability: float = DEGREE_OF_STABILITY,
             control_weight: float = CONTROL_WEIGHT) -> tuple[float, float, float, float]:
    """Gain row K (ohm per m, per m/s, per m, per m/s) of the procedure in the module docstring.

    Parameters
    ----------
    equilibrium : the equilibrium the law holds.
    degree_of_stability : a >= 0; every closed-loop pole has Re < -a w.
    control_weight : rho > 0, the weight of (delta Res / Res*)^2 against |z|^2.

    Raises
    ------
    ParameterError
        If a or rho is out of range, or the Riccati equation has no stabilizing solution.
    """
    from scipy.linalg import solve_continuous_are

    if not (np.isfinite(degree_of_stability) and degree_of_stability >= 0.0):
        raise ParameterError(f"degree_of_stability = {degree_of_stability!r} must be finite and >= 0")
    if not (np.isfinite(control_weight) and control_weight > 0.0):
        raise ParameterError(f"control_weight = {control_weight!r} must be finite and > 0")
    lin = equilibrium.linearization
    scale, omega, res_star = scaling(equilibrium)
    inverse = np.linalg.inv(scale)
    a_scaled = inverse @ lin.a_matrix @ scale / omega + degree_of_stability * np.eye(4)
    b_scaled = (inverse @ lin.b_vector * res_star / omega).reshape(4, 1)
    try:
        riccati = solve_continuous_are(a_scaled, b_scaled, np.eye(4), np.array([[control_weight]]))
    except (np.linalg.LinAlgError, ValueError) as error:
        raise ParameterError(f"no LQR gain at Res_u = {equilibrium.res_u_ohm:g} ohm: {error}") from None
    gain = (b_scaled.T @ riccati).ravel() / control_weight @ inverse * res_star
    return tuple(float(k) for k in gain)


@functools.lru_cache(maxsize=4096)
def designed_gain(equilibrium: Equilibrium) -> tuple[float, float, float, float]:
    """The designed gain of ``equilibrium`` (``linear_gain: designed``), cached."""
    return lqr_gain(equilibrium)


def closed_loop_poles(equilibrium: Equilibrium, gain: tuple[float, ...]) -> np.ndarray:
    """eig(A - b K) of the linearization (1/s), sorted by real part then imaginary part."""
    lin = equilibrium.linearization
    poles = np.linalg.eigvals(lin.a_matrix - np.outer(lin.b_vector, np.asarray(gain, dtype=float)))
    return np.array(sorted(poles, key=lambda p: (p.real, p.imag)))
