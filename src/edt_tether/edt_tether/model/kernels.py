"""Numeric kernels: the one source of the equations for every path.

Eq. (14) (EMF and current), the constant-tension arc (Eqs. 7, 11, 20, 21), Eqs. (30)-(31)
(accelerations of A), RK4 over a control period, the rest-point residual of Eq. (22), the
quintic reference, the linear law (Sec. IV), Eqs. (32)-(33) (feedback linearization), the
current limit and the potentiometer, written as plain functions of floats and tuples.

Two executions of the same source:

- the scalar path (:class:`~edt_tether.model.dynamics.TetherModel`,
  :class:`~edt_tether.model.plant.TetherPlant`, the control laws, the potentiometer; used by
  ``simulate()`` and the ROS nodes) calls these functions interpreted, so a node or
  ``edt simulate`` starts without a compiler (importing numba alone takes ~0.9 s here);
- the batch kernel (:mod:`edt_tether.batch`) compiles the very same functions with numba
  (:func:`edt_tether.batch.compiled_kernels`) and runs thousands of closed loops per second.

Rules that keep the source compilable and the two executions equal: arguments and results
are floats, ints, bools and tuples (the NamedTuples below); only :mod:`math`; no exceptions
(a model event is a status code, the Python wrappers raise the typed errors of
:mod:`edt_tether.model.errors` from it); a kernel calls only kernels defined above it;
``sqrt(x*x + y*y)`` rather than ``hypot`` (CPython and libm round hypot differently).
"""

from __future__ import annotations

import math
from typing import NamedTuple

PI = math.pi

#: Status codes of a model evaluation (0: valid).
OK = 0
INFEASIBLE_RESISTANCE = 1
NON_FINITE = 2
ZERO_CURRENT = 3
STRAIGHT_TETHER = 4
#: The feedback-linearizing law found the chord as long as the stretched tether (Eq. 21).
STRAIGHT_CHORD = 5
#: An RK4 period ended in a non-finite state.
NON_FINITE_RESULT = 6
#: A law returned a non-finite Res_u (a guard against a defective law; its value is the detail).
NON_FINITE_COMMAND = 7

#: Control laws (the ``law`` of :class:`LawSettings`).
LAW_LINEAR = 1
LAW_FL = 2
LAW_HYBRID = 3
LAW_SCHEDULED = 4

#: Most stages of a scheduled law: :attr:`LawSettings.stages` holds exactly this many (the
#: compiled kernels take one type of law for every case; the unused stages are NaN).
MAX_STAGES = 16

#: Shapes of the reference x_Ad(t) (:func:`reference_point`).
REFERENCE_QUINTIC = 0
REFERENCE_CUBIC = 1

#: Res_u commanded when the law needs a tension the resistor cannot make (T <= 0): the
#: largest resistance, i.e. the least tether force.
OPEN_CIRCUIT_RES_U_OHM = 1.0e6

#: Iteration limits and tolerances.
_MAX_ROOT_ITERATIONS = 60
#: A root step this small (relative) ends the iteration: Halley's error after it is ~step^3.
_ROOT_STEP_TOLERANCE = 1.0e-9
_MAX_FIXED_POINT_ITERATIONS = 20
_FIXED_POINT_TOLERANCE = 1.0e-15


class ModelConstants(NamedTuple):
    """What Eqs. (14), (30), (31) need of :class:`~edt_tether.model.parameters.TetherParameters`."""

    orbit_radius_m: float
    gm_m3_s2: float
    omega_rad_s: float
    field_tesla: float
    b0_omega: float
    quadratic: float
    """1/2 with the quadratic term of Eq. (14), else 0."""
    length_m: float
    stiffness_n: float
    max_tension_n: float
    mass_kg: float
    min_load_n_m: float
    """min_current_a * B0: below this Lorentz load the model reports zero current."""
    res_i_ohm: float


class PotentiometerSettings(NamedTuple):
    """Range, rate limit, lag and quantization of the resistor (ideal: 0, inf, inf, 0, 0)."""

    min_ohm: float
    max_ohm: float
    rate_limit_ohm_s: float
    time_constant_s: float
    quantization_ohm: float


class StageSettings(NamedTuple):
    """One linear law of a scheduled maneuver, and the ball in which the law switches to it."""

    x_m: float
    """The stage's equilibrium (m) and total resistance Res* (ohm)."""
    y_m: float
    res_total_ohm: float
    gain_x: float
    gain_x_dot: float
    gain_y: float
    gain_y_dot: float
    entry_x_m: float
    """Centre (m) of the entry ball: the law switches to this stage once
    |p_A - entry| + |v_A| / w <= entry_radius_m (see :func:`in_entry_ball`)."""
    entry_y_m: float
    entry_radius_m: float


#: Fields of a :class:`StageSettings` (a law's table row holds MAX_STAGES of them).
STAGE_FIELDS = 10
#: The stages of every law that is not scheduled.
NO_STAGES = (StageSettings(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan,
                           math.nan, math.nan),) * MAX_STAGES


class LawSettings(NamedTuple):
    """Everything a control law needs that does not change during a maneuver."""

    law: int
    """LAW_LINEAR, LAW_FL, LAW_HYBRID or LAW_SCHEDULED."""
    gain_x: float
    gain_x_dot: float
    gain_y: float
    gain_y_dot: float
    target_x_m: float
    target_y_m: float
    target_res_total_ohm: float
    ref_start_m: float
    ref_end_m: float
    ref_duration_s: float
    ref_start_time_s: float
    k1_per_s: float
    k2_per_s2: float
    implicit: bool
    switch_radius_m: float
    max_current_a: float
    """Current limit |I| <= max_current_a (inf: none)."""
    stage_count: int = 0
    """Scheduled: stages in use, 1 .. MAX_STAGES (the last is the target's law)."""
    stages: tuple[StageSettings, ...] = NO_STAGES
    """Scheduled: exactly MAX_STAGES stages, the first ``stage_count`` in use."""
    reference_shape: int = REFERENCE_QUINTIC
    """Shape of x_Ad(t) of the FL law: REFERENCE_QUINTIC (the core's) or REFERENCE_CUBIC."""


class LawState(NamedTuple):
    """What a law remembers between control steps."""

    previous_res_u_ohm: float
    """The explicit FL variant evaluates alpha and R_t at this resistance."""
    alpha_guess_rad: float
    """Warm start of the explicit FL variant's arc solve (the implicit law is history-free)."""
    switch_time_s: float
    """Hybrid: time of the hand-over to the linear law; scheduled: to the last stage (NaN: not yet)."""
    stage_index: int = 0
    """Scheduled: the stage whose law is in use."""


class LawOutput(NamedTuple):
    """One command of a law, with its status (OK, or the model event that stopped it)."""

    res_u_ohm: float
    mode: int
    """0 hold, 1 linear, 2 feedback linearization, 3 hybrid-linear (ResistanceCommand.MODE_*)."""
    x_ref_m: float
    x_ref_dot_m_s: float
    authority: bool
    current_limited: bool
    status: int
    detail: float
    """The value behind a non-OK status (the chord-to-arc ratio of STRAIGHT_CHORD)."""


class RunTotals(NamedTuple):
    """Running figures of a closed-loop run, from which its summary is computed."""

    samples: int
    res_total_min_ohm: float
    res_total_max_ohm: float
    res_u_commanded_min_ohm: float
    authority_lost: int
    current_limited: int
    current_abs_max_a: float
    window_samples: int
    window_y_min_m: float
    window_y_max_m: float
    final_time_s: float
    final_x_m: float
    final_x_dot_m_s: float
    final_y_m: float
    final_y_dot_m_s: float


def emf_v(c: ModelConstants, x_m: float, y_m: float) -> float:
    """EMF across the tether (V): B0 w (R0 x_A + (1/2) |p_AB|^2), Eq. (14)."""
    return c.b0_omega * (c.orbit_radius_m * x_m + c.quadratic * (x_m * x_m + y_m * y_m))


def guess_sin_cos(guess_rad: float) -> tuple[float, float]:
    """(sin, cos) of a warm start; NaN for a non-finite one, which :func:`warm_concave_root`
    replaces by pi as any guess outside its bracket (Python's math.sin raises on inf)."""
    if math.isfinite(guess_rad):
        return math.sin(guess_rad), math.cos(guess_rad)
    return math.nan, math.nan


def concave_root(length: float, chord: float, alpha_min: float, alpha_low: float,
                 guess: float) -> tuple[float, float, float]:
    """Root in (alpha_low, pi) of the concave g(a) = L sin(a) - d (a - alpha_min), with sin and cos
    (:func:`warm_concave_root` from ``guess``)."""
    sin_guess, cos_guess = guess_sin_cos(guess)
    return warm_concave_root(length, chord, alpha_min, alpha_low, guess, sin_guess, cos_guess)


def warm_concave_root(length: float, chord: float, alpha_min: float, alpha_low: float, guess: float,
                      sin_guess: float, cos_guess: float) -> tuple[float, float, float]:
    """Root in (alpha_low, pi) of the concave g(a) = L sin(a) - d (a - alpha_min), with sin and cos,
    from ``guess`` and its sine and cosine (a guess outside the bracket starts from pi).

    Safeguarded Halley iteration (g'' = -L sin a is free): from a warm start two iterations
    reach round-off. The step that ends the iteration is below 1e-9 relative, so its error
    (~step^3) is far below an ulp, and sin and cos of the root follow from those of the last
    iterate by the angle-sum formula to the same accuracy. Those of a previous root are
    therefore as good a start as sin and cos of it evaluated again: the integrator's stages
    pass them on (:func:`rk4_advance`), which saves two of a stage's four trigonometric calls.
    """
    if alpha_low < guess < PI:
        alpha, sin_a, cos_a = guess, sin_guess, cos_guess
    else:
        alpha = PI
        sin_a = math.sin(alpha)
        cos_a = math.cos(alpha)
    for _ in range(_MAX_ROOT_ITERATIONS):
        residual = length * sin_a - chord * (alpha - alpha_min)
        slope = length * cos_a - chord
        if slope < 0.0:
            newton = -residual / slope
            scale = 1.0 - 0.5 * newton * length * sin_a / slope
            new_alpha = alpha + (newton / scale if scale > 0.5 else newton)
        else:
            new_alpha = PI
        # g is concave: the clamps keep every iterate inside the bracket
        if new_alpha >= PI:
            new_alpha = 0.5 * (alpha + PI)
        elif new_alpha <= alpha_low:
            new_alpha = 0.5 * (alpha + alpha_low)
        step = new_alpha - alpha
        if abs(step) <= _ROOT_STEP_TOLERANCE * new_alpha:
            half_step2 = 0.5 * step * step
            return (new_alpha, sin_a * (1.0 - half_step2) + cos_a * step,
                    cos_a * (1.0 - half_step2) - sin_a * step)
        alpha = new_alpha
        sin_a = math.sin(alpha)
        cos_a = math.cos(alpha)
    return alpha, sin_a, cos_a


def inverse_sinc_guess(ratio: float) -> float:
    """alpha with sin(alpha)/alpha ~= ratio in (0, 1), to 2e-5 relative: a start from which
    :func:`concave_root` needs two iterations.

    With u = 1 - ratio, alpha = sqrt(6 u) f(u), f a (3, 2) rational fit of the exact inverse
    (f -> 1 + 3u/20 as u -> 0, the small-angle series; f(1) = pi / sqrt(6)).
    """
    u = 1.0 - ratio
    return (math.sqrt(6.0 * u) * (1.0 + u * (-0.99570806 + u * (0.18781135 + u * 0.00921971)))
            / (1.0 + u * (-1.14575363 + u * 0.30272573)))


def arc_alpha(chord_m: float, load_n_m: float, length_m: float, stiffness_n: float,
              max_tension_n: float, guess_rad: float, sin_guess: float,
              cos_guess: float) -> tuple[float, float, float]:
    """(alpha, sin alpha, cos alpha) of the arc of Eqs. (7), (11), (20), (21); alpha = -1 if
    the tension would exceed ``max_tension_n`` (near-straight tether). The warm start is
    ``guess_rad`` with its sine and cosine (:func:`warm_concave_root`).

    With alpha_min = k L / (2 EA), T = k L / (2 (alpha - alpha_min)) and Eq. (21) becomes
    g(alpha) = L sin(alpha) - d (alpha - alpha_min) = 0 (module docstring of
    :mod:`edt_tether.model.arc`); T <= T_max means alpha >= alpha_min + k L / (2 T_max).
    """
    alpha_min = load_n_m * length_m / (2.0 * stiffness_n)
    alpha_low = alpha_min + load_n_m * length_m / (2.0 * max_tension_n)
    if not alpha_low < PI:
        return -1.0, 0.0, 0.0
    alpha, sin_a, cos_a = warm_concave_root(length_m, chord_m, alpha_min, alpha_min, guess_rad,
                                            sin_guess, cos_guess)
    if alpha <= alpha_low:
        return -1.0, 0.0, 0.0
    return alpha, sin_a, cos_a


def tether_load(c: ModelConstants, x_m: float, y_m: float,
                res_total_ohm: float) -> tuple[float, float, float, float, int]:
    """(EMF, I, sgn I, Lorentz load k = |I| B0, status) at a position, Eq. (14)."""
    if not res_total_ohm > 0.0:
        return 0.0, 0.0, 1.0, 0.0, INFEASIBLE_RESISTANCE
    emf = c.b0_omega * (c.orbit_radius_m * x_m + c.quadratic * (x_m * x_m + y_m * y_m))
    current = emf / res_total_ohm
    sign = 1.0 if current > 0.0 else -1.0
    load = current * sign * c.field_tesla
    # load > 0 too: min_current_a = 0 is allowed, and a zero load has no arc (R_t = T / k)
    if not (load >= c.min_load_n_m and load > 0.0):
        if not (math.isfinite(current) and math.isfinite(res_total_ohm)):
            return emf, current, sign, load, NON_FINITE
        return emf, current, sign, load, ZERO_CURRENT
    return emf, current, sign, load, OK


def tether_arc(c: ModelConstants, x_m: float, y_m: float, res_total_ohm: float, guess_rad: float,
               sin_guess: float, cos_guess: float
               ) -> tuple[float, float, float, float, float, float, float, int]:
    """(EMF, I, sgn I, alpha, sin alpha, cos alpha, T, status): current and arc at a position,
    from the warm start ``guess_rad`` and its sine and cosine (returned for a model event)."""
    emf, current, sign, load, status = tether_load(c, x_m, y_m, res_total_ohm)
    if status != OK:
        return emf, current, sign, guess_rad, sin_guess, cos_guess, 0.0, status
    chord = math.sqrt(x_m * x_m + y_m * y_m)
    alpha, sin_a, cos_a = arc_alpha(chord, load, c.length_m, c.stiffness_n, c.max_tension_n, guess_rad,
                                    sin_guess, cos_guess)
    if alpha < 0.0:
        return emf, current, sign, guess_rad, sin_guess, cos_guess, 0.0, STRAIGHT_TETHER
    tension = load * c.length_m / (2.0 * (alpha - load * c.length_m / (2.0 * c.stiffness_n)))
    return emf, current, sign, alpha, sin_a, cos_a, tension, OK


def arc_accelerations(c: ModelConstants, x_m: float, y_m: float, x_dot_m_s: float, y_dot_m_s: float,
                      sign: float, sin_alpha: float, cos_alpha: float,
                      tension_n: float) -> tuple[float, float]:
    """(x_A_ddot, y_A_ddot) in m/s^2 of Eqs. (30)-(31) for a solved arc (sgn I, alpha, T)."""
    chord = math.sqrt(x_m * x_m + y_m * y_m)
    omega = c.omega_rad_s
    radial = c.orbit_radius_m + x_m
    radius2 = radial * radial + y_m * y_m
    spring = omega * omega - c.gm_m3_s2 / (radius2 * math.sqrt(radius2))
    pull = tension_n / (c.mass_kg * chord)
    sin_signed = sin_alpha * sign
    return (radial * spring + 2.0 * omega * y_dot_m_s - pull * (x_m * cos_alpha - y_m * sin_signed),
            y_m * spring - 2.0 * omega * x_dot_m_s - pull * (y_m * cos_alpha + x_m * sin_signed))


def accelerations(c: ModelConstants, x_m: float, y_m: float, x_dot_m_s: float, y_dot_m_s: float,
                  res_total_ohm: float, guess_rad: float) -> tuple[float, float, float, int]:
    """(x_A_ddot, y_A_ddot, alpha, status): Eqs. (30)-(31) in m/s^2; alpha is the next warm start
    (:func:`warm_accelerations` from ``guess_rad``)."""
    sin_guess, cos_guess = guess_sin_cos(guess_rad)
    ax, ay, alpha, _, _, status = warm_accelerations(c, x_m, y_m, x_dot_m_s, y_dot_m_s, res_total_ohm,
                                                     guess_rad, sin_guess, cos_guess)
    return ax, ay, alpha, status


def warm_accelerations(c: ModelConstants, x_m: float, y_m: float, x_dot_m_s: float, y_dot_m_s: float,
                       res_total_ohm: float, guess_rad: float, sin_guess: float,
                       cos_guess: float) -> tuple[float, float, float, float, float, int]:
    """(x_A_ddot, y_A_ddot, alpha, sin alpha, cos alpha, status): Eqs. (30)-(31) in m/s^2 from the
    warm start ``guess_rad`` and its sine and cosine; alpha with its sine and cosine is the next
    warm start (the given one on a model event)."""
    _, _, sign, alpha, sin_a, cos_a, tension, status = tether_arc(c, x_m, y_m, res_total_ohm, guess_rad,
                                                                  sin_guess, cos_guess)
    if status != OK:
        return 0.0, 0.0, guess_rad, sin_guess, cos_guess, status
    ax, ay = arc_accelerations(c, x_m, y_m, x_dot_m_s, y_dot_m_s, sign, sin_a, cos_a, tension)
    return ax, ay, alpha, sin_a, cos_a, OK


def rk4_advance(c: ModelConstants, x_m: float, x_dot_m_s: float, y_m: float, y_dot_m_s: float,
                res_total_ohm: float, duration_s: float, substep_s: float, guess_rad: float
                ) -> tuple[float, float, float, float, float, int, float, float]:
    """Eq. (28) integrated over ``duration_s`` with the resistance held (classic RK4).

    Returns (x, x_dot, y, y_dot, alpha warm start, status, x, y of the failing stage). On a
    model event the state is the one given (the period is not applied).
    """
    steps = max(1, math.ceil(duration_s / substep_s - 1e-9))
    h = duration_s / steps
    half = 0.5 * h
    x, xd, y, yd = x_m, x_dot_m_s, y_m, y_dot_m_s
    # each stage starts from the previous stage's root, with its sine and cosine
    sin_g, cos_g = guess_sin_cos(guess_rad)
    for _ in range(steps):
        a1x, a1y, guess_rad, sin_g, cos_g, status = warm_accelerations(c, x, y, xd, yd, res_total_ohm,
                                                                       guess_rad, sin_g, cos_g)
        if status != OK:
            return x_m, x_dot_m_s, y_m, y_dot_m_s, guess_rad, status, x, y
        v2x, v2y = xd + half * a1x, yd + half * a1y
        p2x, p2y = x + half * xd, y + half * yd
        a2x, a2y, guess_rad, sin_g, cos_g, status = warm_accelerations(
            c, p2x, p2y, v2x, v2y, res_total_ohm, guess_rad, sin_g, cos_g)
        if status != OK:
            return x_m, x_dot_m_s, y_m, y_dot_m_s, guess_rad, status, p2x, p2y
        v3x, v3y = xd + half * a2x, yd + half * a2y
        p3x, p3y = x + half * v2x, y + half * v2y
        a3x, a3y, guess_rad, sin_g, cos_g, status = warm_accelerations(
            c, p3x, p3y, v3x, v3y, res_total_ohm, guess_rad, sin_g, cos_g)
        if status != OK:
            return x_m, x_dot_m_s, y_m, y_dot_m_s, guess_rad, status, p3x, p3y
        v4x, v4y = xd + h * a3x, yd + h * a3y
        p4x, p4y = x + h * v3x, y + h * v3y
        a4x, a4y, guess_rad, sin_g, cos_g, status = warm_accelerations(
            c, p4x, p4y, v4x, v4y, res_total_ohm, guess_rad, sin_g, cos_g)
        if status != OK:
            return x_m, x_dot_m_s, y_m, y_dot_m_s, guess_rad, status, p4x, p4y
        x += h * (xd + 2.0 * v2x + 2.0 * v3x + v4x) / 6.0
        y += h * (yd + 2.0 * v2y + 2.0 * v3y + v4y) / 6.0
        xd += h * (a1x + 2.0 * a2x + 2.0 * a3x + a4x) / 6.0
        yd += h * (a1y + 2.0 * a2y + 2.0 * a3y + a4y) / 6.0
    if not (math.isfinite(x) and math.isfinite(xd) and math.isfinite(y) and math.isfinite(yd)):
        return x_m, x_dot_m_s, y_m, y_dot_m_s, guess_rad, NON_FINITE_RESULT, x, y
    return x, xd, y, yd, guess_rad, OK, x, y


def rest_residual(c: ModelConstants, x_m: float, y_m: float, res_total_ohm: float,
                  guess_rad: float) -> tuple[float, float, float, int]:
    """The accelerations of A at rest divided by w^2 (m): zero at a relative equilibrium, Eq. (22)."""
    ax, ay, alpha, status = accelerations(c, x_m, y_m, 0.0, 0.0, res_total_ohm, guess_rad)
    scale = c.omega_rad_s * c.omega_rad_s
    return ax / scale, ay / scale, alpha, status


def polish_rest_point(c: ModelConstants, res_total_ohm: float, x_m: float, y_m: float,
                      max_iterations: int) -> tuple[float, float, float, float, int]:
    """Damped Newton on :func:`rest_residual` from (x_m, y_m) with a central-difference Jacobian.

    Returns (x, y, |residual| in m, alpha, iterations); a point where the model has no valid
    solution counts as an infinite residual, so the line search steps back into the valid
    region. The iteration ends when a step is below 1e-13 of |p_AB| (round-off) or no longer
    reduces the residual; the caller judges convergence by the residual.
    """
    rx, ry, alpha, status = rest_residual(c, x_m, y_m, res_total_ohm, PI)
    norm = math.sqrt(rx * rx + ry * ry) if status == OK else math.inf
    iterations = 0
    while iterations < max_iterations and norm > 0.0:
        iterations += 1
        size = math.sqrt(x_m * x_m + y_m * y_m)
        delta = 1.0e-6 * size
        jxx_p, jyx_p, _, s1 = rest_residual(c, x_m + delta, y_m, res_total_ohm, alpha)
        jxx_m, jyx_m, _, s2 = rest_residual(c, x_m - delta, y_m, res_total_ohm, alpha)
        jxy_p, jyy_p, _, s3 = rest_residual(c, x_m, y_m + delta, res_total_ohm, alpha)
        jxy_m, jyy_m, _, s4 = rest_residual(c, x_m, y_m - delta, res_total_ohm, alpha)
        if s1 != OK or s2 != OK or s3 != OK or s4 != OK:
            break
        jxx = (jxx_p - jxx_m) / (2.0 * delta)
        jyx = (jyx_p - jyx_m) / (2.0 * delta)
        jxy = (jxy_p - jxy_m) / (2.0 * delta)
        jyy = (jyy_p - jyy_m) / (2.0 * delta)
        determinant = jxx * jyy - jxy * jyx
        if determinant == 0.0 or not math.isfinite(determinant):
            break
        step_x = -(jyy * rx - jxy * ry) / determinant
        step_y = -(jxx * ry - jyx * rx) / determinant
        fraction = 1.0
        improved = False
        for _ in range(20):
            tx, ty = x_m + fraction * step_x, y_m + fraction * step_y
            qx, qy, q_alpha, q_status = rest_residual(c, tx, ty, res_total_ohm, alpha)
            q_norm = math.sqrt(qx * qx + qy * qy) if q_status == OK else math.inf
            if q_norm < norm:
                x_m, y_m, rx, ry, alpha, norm = tx, ty, qx, qy, q_alpha, q_norm
                improved = True
                break
            fraction *= 0.5
        if not improved or fraction * math.sqrt(step_x * step_x + step_y * step_y) <= 1.0e-13 * size:
            break
    return x_m, y_m, norm, alpha, iterations


def quintic_reference(start_m: float, end_m: float, duration_s: float, start_time_s: float,
                      time_s: float) -> tuple[float, float, float]:
    """(x_Ad, x_Ad_dot, x_Ad_ddot): the rest-to-rest quintic from ``start_m`` to ``end_m``.

    .. math:: x_{Ad} = x_0 + (x_1 - x_0)(10\\tau^3 - 15\\tau^4 + 6\\tau^5),\\quad
              \\tau = (t - t_0)/T_m \\in [0, 1]
    """
    # Powers as products: Python's float ** int is libm's pow (one rounding), numba's repeated
    # multiplication; tau**3 differed by an ulp between simulate() and the compiled batch.
    tau = min(max((time_s - start_time_s) / duration_s, 0.0), 1.0)
    tau2 = tau * tau
    rest = 1.0 - tau
    span = end_m - start_m
    shape = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2)
    slope = 30.0 * tau2 * (rest * rest)
    curvature = 60.0 * tau * rest * (1.0 - 2.0 * tau)
    return (start_m + span * shape, span * slope / duration_s, span * curvature / (duration_s * duration_s))


def cubic_reference(start_m: float, end_m: float, duration_s: float, start_time_s: float,
                    time_s: float) -> tuple[float, float, float]:
    """(x_Ad, x_Ad_dot, x_Ad_ddot): the rest-to-rest cubic, a less smooth alternative to the quintic.

    .. math:: x_{Ad} = x_0 + (x_1 - x_0)(3\\tau^2 - 2\\tau^3),\\quad \\tau = (t - t_0)/T_m \\in [0, 1]

    The velocity is continuous; the acceleration jumps to +-6 (x_1 - x_0) / T_m^2 at both ends
    and is 0 outside the maneuver.
    """
    elapsed = time_s - start_time_s
    inside = 0.0 <= elapsed <= duration_s
    tau = min(max(elapsed / duration_s, 0.0), 1.0)
    span = end_m - start_m
    return (start_m + span * tau * tau * (3.0 - 2.0 * tau), span * 6.0 * tau * (1.0 - tau) / duration_s,
            span * 6.0 * (1.0 - 2.0 * tau) / (duration_s * duration_s) if inside else 0.0)


def reference_point(law: LawSettings, time_s: float) -> tuple[float, float, float]:
    """x_Ad(t) and its first two derivatives in the shape ``law.reference_shape`` names."""
    if law.reference_shape == REFERENCE_CUBIC:
        return cubic_reference(law.ref_start_m, law.ref_end_m, law.ref_duration_s, law.ref_start_time_s,
                               time_s)
    return quintic_reference(law.ref_start_m, law.ref_end_m, law.ref_duration_s, law.ref_start_time_s, time_s)


def current_floor_res_u_ohm(c: ModelConstants, x_m: float, y_m: float, max_current_a: float) -> float:
    """Smallest Res_u that keeps |I| <= max_current_a at this position: |EMF| / I_max - Res_i."""
    return abs(emf_v(c, x_m, y_m)) / max_current_a - c.res_i_ohm


def limit_current(c: ModelConstants, law: LawSettings, x_m: float, y_m: float,
                  res_u_ohm: float) -> tuple[float, bool]:
    """(Res_u, whether the plasma contactor's current limit raised it)."""
    if not law.max_current_a < math.inf:
        return res_u_ohm, False
    floor = current_floor_res_u_ohm(c, x_m, y_m, law.max_current_a)
    if res_u_ohm < floor:
        return floor, True
    return res_u_ohm, False


def linear_command(c: ModelConstants, law: LawSettings, x_m: float, x_dot_m_s: float, y_m: float,
                   y_dot_m_s: float, mode: int) -> LawOutput:
    """Res = Res* - K (Z - Z*) about the target equilibrium (Sec. IV, Eq. 29)."""
    delta_res = -(law.gain_x * (x_m - law.target_x_m) + law.gain_x_dot * x_dot_m_s
                  + law.gain_y * (y_m - law.target_y_m) + law.gain_y_dot * y_dot_m_s)
    res_u, limited = limit_current(c, law, x_m, y_m, law.target_res_total_ohm + delta_res - c.res_i_ohm)
    return LawOutput(res_u, mode, law.target_x_m, 0.0, True, limited, OK, 0.0)


def fl_required_load(c: ModelConstants, law: LawSettings, state: LawState, ref_x_m: float,
                     ref_x_dot_m_s: float, ref_x_ddot_m_s2: float, x_m: float, x_dot_m_s: float,
                     y_m: float, y_dot_m_s: float) -> tuple[float, float, float, int, float]:
    """(T of Eq. 33 in N, |I| in A that makes it, the explicit variant's arc warm start, status,
    detail) for the reference point.

    Eq. (32) imposes x_A_ddot = v; Eq. (33) is the tension Eq. (30) needs for it. alpha, R_t
    depend on Res only through the stretch ||r'|| = 1 + T/EA (Eq. 21:
    d = ||r'|| L sin(alpha)/alpha), so a fixed-point iteration on T converges to round-off in
    two or three passes; then |I| = 2 alpha T / (||r'|| L B0) (Eqs. 11, 20). The explicit
    variant (``law.implicit`` false, the paper's "previous-step value") evaluates alpha and
    R_t at the previous resistance instead. T <= 0: the law asks for a push (no authority).
    ``detail`` is the total resistance of a failed arc evaluation (explicit variant) or the
    chord-to-arc ratio of STRAIGHT_CHORD.
    """
    v = ref_x_ddot_m_s2 - law.k1_per_s * (x_dot_m_s - ref_x_dot_m_s) - law.k2_per_s2 * (x_m - ref_x_m)
    omega = c.omega_rad_s
    radial = c.orbit_radius_m + x_m
    radius2 = radial * radial + y_m * y_m
    chord = math.sqrt(x_m * x_m + y_m * y_m)
    drive = (-v + radial * omega * omega + 2.0 * y_dot_m_s * omega
             - c.gm_m3_s2 * radial / (radius2 * math.sqrt(radius2)))
    sign = 1.0 if emf_v(c, x_m, y_m) > 0.0 else -1.0
    if not law.implicit:
        res_total = max(state.previous_res_u_ohm, 0.0) + c.res_i_ohm
        guess = state.alpha_guess_rad
        sin_guess, cos_guess = guess_sin_cos(guess)
        _, current, _, alpha, sin_a, cos_a, arc_tension, status = tether_arc(
            c, x_m, y_m, res_total, guess, sin_guess, cos_guess)
        if status != OK:
            return 0.0, 0.0, state.alpha_guess_rad, status, res_total
        lever = x_m * cos_a - y_m * sin_a * sign
        tension = c.mass_kg * chord * drive / lever if lever != 0.0 else math.inf
        radius = arc_tension / (abs(current) * c.field_tesla)
        return tension, max(tension, 0.0) / (radius * c.field_tesla), alpha, OK, 0.0
    tension, stretch, alpha = math.nan, 1.0, -1.0
    for _ in range(_MAX_FIXED_POINT_ITERATIONS):
        ratio = chord / (stretch * c.length_m)
        if not 0.0 < ratio < 1.0:
            return 0.0, 0.0, state.alpha_guess_rad, STRAIGHT_CHORD, ratio
        if alpha < 0.0:
            alpha = inverse_sinc_guess(ratio)
        alpha, sin_a, cos_a = concave_root(1.0, ratio, 0.0, 0.0, alpha)
        lever = x_m * cos_a - y_m * sin_a * sign
        new_tension = c.mass_kg * chord * drive / lever if lever != 0.0 else math.inf
        # A contraction with factor rho = |dT/dalpha dalpha/ds ds/dT| leaves an error of at most
        # rho / (1 - rho) |T_k - T_{k-1}| after pass k (sinc(alpha) = d / (s L), s = 1 + T / EA).
        sinc_slope = (alpha * cos_a - sin_a) / (alpha * alpha)
        lever_slope = -x_m * sin_a - y_m * cos_a * sign
        rho = (abs(new_tension * lever_slope / lever) * abs(ratio / (stretch * sinc_slope)) / c.stiffness_n
               if lever != 0.0 and sinc_slope != 0.0 else math.inf)
        change = abs(new_tension - tension)
        bound = _FIXED_POINT_TOLERANCE * abs(new_tension)
        converged = change <= bound or (rho < 0.5 and rho / (1.0 - rho) * change <= bound)
        tension = new_tension
        stretch = 1.0 + max(tension, 0.0) / c.stiffness_n
        if converged:
            break
    current = 2.0 * alpha * max(tension, 0.0) / (stretch * c.length_m * c.field_tesla)
    return tension, current, state.alpha_guess_rad, OK, 0.0


def fl_command(c: ModelConstants, law: LawSettings, state: LawState, ref_x_m: float,
               ref_x_dot_m_s: float, ref_x_ddot_m_s2: float, x_m: float, x_dot_m_s: float,
               y_m: float, y_dot_m_s: float) -> tuple[LawOutput, LawState]:
    """Res_u realising Eq. (32) at this state (Eq. 33), or the open-circuit value if T <= 0."""
    tension, current, alpha, status, detail = fl_required_load(
        c, law, state, ref_x_m, ref_x_dot_m_s, ref_x_ddot_m_s2, x_m, x_dot_m_s, y_m, y_dot_m_s)
    if status != OK:
        return LawOutput(0.0, 2, ref_x_m, ref_x_dot_m_s, True, False, status, detail), state
    if not (tension > 0.0 and current > 0.0 and math.isfinite(tension)):
        return LawOutput(OPEN_CIRCUIT_RES_U_OHM, 2, ref_x_m, ref_x_dot_m_s, False, False, OK, 0.0), state
    res_u, limited = limit_current(c, law, x_m, y_m, abs(emf_v(c, x_m, y_m)) / current - c.res_i_ohm)
    return (LawOutput(res_u, 2, ref_x_m, ref_x_dot_m_s, True, limited, OK, 0.0),
            LawState(res_u, alpha, state.switch_time_s, state.stage_index))


def in_switch_ball(c: ModelConstants, law: LawSettings, x_m: float, x_dot_m_s: float, y_m: float,
                   y_dot_m_s: float) -> bool:
    """Hybrid hand-over test: |x - x*|/r + |y - y*|/r + (|x_dot| + |y_dot|)/(w r) <= 1."""
    radius = law.switch_radius_m
    measure = ((abs(x_m - law.target_x_m) + abs(y_m - law.target_y_m)) / radius
               + (abs(x_dot_m_s) + abs(y_dot_m_s)) / (c.omega_rad_s * radius))
    return measure <= 1.0


def in_entry_ball(c: ModelConstants, stage: StageSettings, x_m: float, x_dot_m_s: float, y_m: float,
                  y_dot_m_s: float) -> bool:
    """Scheduled hand-over test: |p_A - entry| + |v_A| / w <= entry_radius_m."""
    dx = x_m - stage.entry_x_m
    dy = y_m - stage.entry_y_m
    measure = (math.sqrt(dx * dx + dy * dy)
               + math.sqrt(x_dot_m_s * x_dot_m_s + y_dot_m_s * y_dot_m_s) / c.omega_rad_s)
    return measure <= stage.entry_radius_m


def scheduled_command(c: ModelConstants, law: LawSettings, state: LawState, time_s: float, x_m: float,
                      x_dot_m_s: float, y_m: float, y_dot_m_s: float) -> tuple[LawOutput, LawState]:
    """The stage law in use, after moving on (latched) to every next stage whose entry ball holds Z.

    Stage k's law is Res = Res*_k - K_k (Z - Z*_k) (Sec. IV, Eq. 29, about the k-th equilibrium
    of the family), in mode 1; the state's ``switch_time_s`` is when the last stage took over.
    """
    index = state.stage_index
    while index + 1 < law.stage_count and in_entry_ball(c, law.stages[index + 1], x_m, x_dot_m_s, y_m,
                                                          y_dot_m_s):
        index += 1
    switch_time = state.switch_time_s
    if index != state.stage_index and index == law.stage_count - 1:
        switch_time = time_s
    stage = law.stages[index]
    delta_res = -(stage.gain_x * (x_m - stage.x_m) + stage.gain_x_dot * x_dot_m_s
                  + stage.gain_y * (y_m - stage.y_m) + stage.gain_y_dot * y_dot_m_s)
    res_u, limited = limit_current(c, law, x_m, y_m, stage.res_total_ohm + delta_res - c.res_i_ohm)
    return (LawOutput(res_u, 1, stage.x_m, 0.0, True, limited, OK, 0.0),
            LawState(state.previous_res_u_ohm, state.alpha_guess_rad, switch_time, index))


def law_command(c: ModelConstants, law: LawSettings, state: LawState, time_s: float, x_m: float,
                x_dot_m_s: float, y_m: float, y_dot_m_s: float) -> tuple[LawOutput, LawState]:
    """The command of ``law`` at (t, Z) and the law's new state.

    Hybrid: feedback linearization until the reference has ended and Z is in the switching
    ball, then (latched) the linear law about the target, in mode 3. Scheduled: the chain of
    linear laws of :func:`scheduled_command`.
    """
    if law.law == LAW_LINEAR:
        return linear_command(c, law, x_m, x_dot_m_s, y_m, y_dot_m_s, 1), state
    if law.law == LAW_SCHEDULED:
        return scheduled_command(c, law, state, time_s, x_m, x_dot_m_s, y_m, y_dot_m_s)
    if law.law == LAW_HYBRID:
        switch_time = state.switch_time_s
        if (math.isnan(switch_time) and time_s >= law.ref_start_time_s + law.ref_duration_s
                and in_switch_ball(c, law, x_m, x_dot_m_s, y_m, y_dot_m_s)):
            switch_time = time_s
            state = LawState(state.previous_res_u_ohm, state.alpha_guess_rad, switch_time, state.stage_index)
        if not math.isnan(switch_time):
            return linear_command(c, law, x_m, x_dot_m_s, y_m, y_dot_m_s, 3), state
    ref_x, ref_xd, ref_xdd = reference_point(law, time_s)
    return fl_command(c, law, state, ref_x, ref_xd, ref_xdd, x_m, x_dot_m_s, y_m, y_dot_m_s)


def quantized(p: PotentiometerSettings, wiper_ohm: float) -> float:
    """The reported resistance: the wiper rounded to ``quantization_ohm`` (half to even)."""
    q = p.quantization_ohm
    return round(wiper_ohm / q) * q if q > 0.0 else wiper_ohm


def potentiometer_update(p: PotentiometerSettings, wiper_ohm: float, command_ohm: float,
                         dt_s: float) -> tuple[float, float, bool, bool, bool, bool]:
    """(wiper, applied Res_u, range limited, rate limited, infeasible, rejected) after ``dt_s``.

    1. a non-finite command is rejected: the wiper holds; 2. the command is clamped to
    [min, max] (below min: infeasible); 3. first-order lag (exact discretisation); 4. rate
    limit; 5. the reported value is rounded to the quantization step (the wiper is not).
    """
    if not math.isfinite(command_ohm):
        return wiper_ohm, quantized(p, wiper_ohm), False, False, False, True
    infeasible = command_ohm < p.min_ohm
    target = min(max(command_ohm, p.min_ohm), p.max_ohm)
    range_limited = target != command_ohm
    if p.time_constant_s > 0.0:
        blend = 1.0 - math.exp(-dt_s / p.time_constant_s)
        target = wiper_ohm + blend * (target - wiper_ohm)
    max_step = p.rate_limit_ohm_s * dt_s
    step = target - wiper_ohm
    rate_limited = abs(step) > max_step
    if rate_limited:
        step = math.copysign(max_step, step)
    wiper_ohm += step
    return wiper_ohm, quantized(p, wiper_ohm), range_limited, rate_limited, infeasible, False


def diverged(target_x_m: float, target_y_m: float, x_m: float, y_m: float, limit_m: float) -> bool:
    """simulate()'s divergence rule: A farther than ``limit_m`` from the target equilibrium."""
    dx = x_m - target_x_m
    dy = y_m - target_y_m
    return math.sqrt(dx * dx + dy * dy) > limit_m


def empty_totals() -> RunTotals:
    """The totals of a run without samples."""
    return RunTotals(0, math.inf, -math.inf, math.inf, 0, 0, 0.0, 0, math.inf, -math.inf,
                     math.nan, math.nan, math.nan, math.nan, math.nan)


def add_sample(totals: RunTotals, c: ModelConstants, window_start_s: float, time_s: float, x_m: float,
               x_dot_m_s: float, y_m: float, y_dot_m_s: float, res_u_commanded_ohm: float,
               res_u_applied_ohm: float, authority: bool, current_limited: bool) -> RunTotals:
    """``totals`` with one control instant added: the command and the applied Res_u of time_s.

    The current is the one that flows right after the actuator update, |EMF| / (Res_u + Res_i).
    A NaN command (a ROS run's gap) leaves the commanded minimum alone.
    """
    res_total = res_u_applied_ohm + c.res_i_ohm
    current = abs(emf_v(c, x_m, y_m)) / res_total if res_total > 0.0 else math.inf
    in_window = time_s >= window_start_s
    return RunTotals(
        totals.samples + 1,
        min(totals.res_total_min_ohm, res_total),
        max(totals.res_total_max_ohm, res_total),
        min(totals.res_u_commanded_min_ohm, res_u_commanded_ohm)
        if res_u_commanded_ohm == res_u_commanded_ohm else totals.res_u_commanded_min_ohm,
        totals.authority_lost + (0 if authority else 1),
        totals.current_limited + (1 if current_limited else 0),
        max(totals.current_abs_max_a, current),
        totals.window_samples + (1 if in_window else 0),
        min(totals.window_y_min_m, y_m) if in_window else totals.window_y_min_m,
        max(totals.window_y_max_m, y_m) if in_window else totals.window_y_max_m,
        time_s, x_m, x_dot_m_s, y_m, y_dot_m_s)


class CasePlan(NamedTuple):
    """What a closed-loop run needs besides the model, the law and the actuator."""

    x_m: float
    """Initial state Z_0 (m, m/s)."""
    x_dot_m_s: float
    y_m: float
    y_dot_m_s: float
    wiper_ohm: float
    """Initial wiper position of the potentiometer (ohm)."""
    steps: int
    """Control steps N: states at t_k = k * period_s, k = 0 .. N."""
    period_s: float
    substep_s: float
    target_x_m: float
    """The maneuver's target equilibrium (m), for the divergence rule."""
    target_y_m: float
    divergence_limit_m: float
    window_start_s: float
    """Start of the summary's window (the end of the reference; -inf for the linear law)."""


class CaseOutcome(NamedTuple):
    """How a closed-loop run ended, and its totals (:mod:`edt_tether.loop`'s rules)."""

    totals: RunTotals
    failure: int
    """0 none, 1 diverged, 2 controller, 3 plant (:class:`edt_tether.loop.Failure`)."""
    failure_time_s: float
    status: int
    """The model status of a controller or plant failure."""
    failure_x_m: float
    """Where the model failed (the RK4 stage of a plant failure), m."""
    failure_y_m: float
    failure_detail: float
    """The total resistance of the failed evaluation, or the FL law's chord-to-arc ratio."""
    infeasible_count: int
    range_limited_count: int
    rate_limited_count: int
    switch_time_s: float


#: Columns of a recorded sample (:func:`run_case`'s ``samples``): t, x, x_dot, y, y_dot, the
#: commanded and the applied Res_u, x_ref, mode, authority, current limited.
SAMPLE_COLUMNS = 11


def run_case(c: ModelConstants, law: LawSettings, law_state: LawState, pot: PotentiometerSettings,
             plan: CasePlan, samples) -> CaseOutcome:
    """One closed-loop run: the sequence of :func:`edt_tether.simulation.simulate`.

    Divergence check, law, potentiometer over one period, sample, RK4 over one period; a
    model event ends the run with its status (the summary's sentence is formatted from it).
    ``samples``: rows of :data:`SAMPLE_COLUMNS`; row k gets sample k if the array has a row k
    (``totals.samples`` rows at most are written). An array of no rows records nothing: one
    compiled entry point serves the runs that record and those that keep only their totals.
    """
    x, xd, y, yd = plan.x_m, plan.x_dot_m_s, plan.y_m, plan.y_dot_m_s
    wiper = plan.wiper_ohm
    totals = empty_totals()
    guess = PI
    infeasible = 0
    range_limited = 0
    rate_limited = 0
    failure = 0
    failure_time = math.nan
    status = OK
    fail_x = math.nan
    fail_y = math.nan
    detail = math.nan
    for step in range(plan.steps + 1):
        time_s = step * plan.period_s
        if diverged(plan.target_x_m, plan.target_y_m, x, y, plan.divergence_limit_m):
            failure, failure_time = 1, time_s
            break
        out, law_state = law_command(c, law, law_state, time_s, x, xd, y, yd)
        if out.status != OK:
            failure, failure_time, status, fail_x, fail_y, detail = 2, time_s, out.status, x, y, out.detail
            break
        if not math.isfinite(out.res_u_ohm):
            failure, failure_time, status, detail = 2, time_s, NON_FINITE_COMMAND, out.res_u_ohm
            fail_x, fail_y = x, y
            break
        wiper, applied, was_range_limited, was_rate_limited, was_infeasible, _ = potentiometer_update(
            pot, wiper, out.res_u_ohm, plan.period_s)
        infeasible += 1 if was_infeasible else 0
        range_limited += 1 if was_range_limited else 0
        rate_limited += 1 if was_rate_limited else 0
        totals = add_sample(totals, c, plan.window_start_s, time_s, x, xd, y, yd, out.res_u_ohm, applied,
                            out.authority, out.current_limited)
        if step < samples.shape[0]:
            row = samples[step]
            row[0], row[1], row[2], row[3], row[4] = time_s, x, xd, y, yd
            row[5], row[6], row[7], row[8] = out.res_u_ohm, applied, out.x_ref_m, float(out.mode)
            row[9] = 1.0 if out.authority else 0.0
            row[10] = 1.0 if out.current_limited else 0.0
        if step == plan.steps:
            break
        res_total = applied + c.res_i_ohm
        nx, nxd, ny, nyd, guess, plant_status, px, py = rk4_advance(c, x, xd, y, yd, res_total,
                                                                     plan.period_s, plan.substep_s, guess)
        if plant_status != OK:
            failure, failure_time, status, fail_x, fail_y, detail = 3, time_s, plant_status, px, py, res_total
            break
        x, xd, y, yd = nx, nxd, ny, nyd
    return CaseOutcome(totals, failure, failure_time, status, fail_x, fail_y, detail, infeasible,
                       range_limited, rate_limited, law_state.switch_time_s)


def constants_from_row(row) -> ModelConstants:
    """:class:`ModelConstants` from a row of floats (:func:`edt_tether.batch.pack` wrote it)."""
    return ModelConstants(row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8],
                          row[9], row[10], row[11])


def stage_from_row(row, start: int) -> StageSettings:
    """:class:`StageSettings` from STAGE_FIELDS floats of a row, from index ``start``."""
    return StageSettings(row[start], row[start + 1], row[start + 2], row[start + 3], row[start + 4],
                         row[start + 5], row[start + 6], row[start + 7], row[start + 8], row[start + 9])


def stages_from_row(row, start: int) -> tuple[StageSettings, ...]:
    """The MAX_STAGES stages of a law's row, from index ``start`` (a tuple numba can type)."""
    n = STAGE_FIELDS
    return (stage_from_row(row, start), stage_from_row(row, start + n), stage_from_row(row, start + 2 * n),
            stage_from_row(row, start + 3 * n), stage_from_row(row, start + 4 * n),
            stage_from_row(row, start + 5 * n), stage_from_row(row, start + 6 * n),
            stage_from_row(row, start + 7 * n), stage_from_row(row, start + 8 * n),
            stage_from_row(row, start + 9 * n), stage_from_row(row, start + 10 * n),
            stage_from_row(row, start + 11 * n), stage_from_row(row, start + 12 * n),
            stage_from_row(row, start + 13 * n), stage_from_row(row, start + 14 * n),
            stage_from_row(row, start + 15 * n))


def law_from_row(row) -> LawSettings:
    """:class:`LawSettings` from a row of floats (the stages flattened after the scalars)."""
    return LawSettings(int(row[0]), row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8],
                       row[9], row[10], row[11], row[12], row[13], row[14] != 0.0, row[15], row[16],
                       int(row[17]), stages_from_row(row, 18), int(row[18 + MAX_STAGES * STAGE_FIELDS]))


def law_state_from_row(row) -> LawState:
    """:class:`LawState` from a row of floats."""
    return LawState(row[0], row[1], row[2], int(row[3]))


def potentiometer_from_row(row) -> PotentiometerSettings:
    """:class:`PotentiometerSettings` from a row of floats."""
    return PotentiometerSettings(row[0], row[1], row[2], row[3], row[4])


def plan_from_row(row) -> CasePlan:
    """:class:`CasePlan` from a row of floats."""
    return CasePlan(row[0], row[1], row[2], row[3], row[4], int(row[5]), row[6], row[7], row[8],
                    row[9], row[10], row[11])


#: Columns of a row of :func:`run_table`'s output: the 15 fields of RunTotals, then the rest
#: of CaseOutcome.
OUTCOME_COLUMNS = 25


def outcome_row(outcome: CaseOutcome, out_row) -> None:
    """Write a :class:`CaseOutcome` into a row of :data:`OUTCOME_COLUMNS` floats."""
    t = outcome.totals
    values = (float(t.samples), t.res_total_min_ohm, t.res_total_max_ohm, t.res_u_commanded_min_ohm,
              float(t.authority_lost), float(t.current_limited), t.current_abs_max_a,
              float(t.window_samples), t.window_y_min_m, t.window_y_max_m, t.final_time_s, t.final_x_m,
              t.final_x_dot_m_s, t.final_y_m, t.final_y_dot_m_s, float(outcome.failure),
              outcome.failure_time_s, float(outcome.status), outcome.failure_x_m, outcome.failure_y_m,
              outcome.failure_detail, float(outcome.infeasible_count),
              float(outcome.range_limited_count), float(outcome.rate_limited_count),
              outcome.switch_time_s)
    for k in range(OUTCOME_COLUMNS):
        out_row[k] = values[k]


def run_table(constants, laws, law_states, pots, plans, out, samples) -> None:
    """:func:`run_case` for every row of the input tables; row i of ``out`` gets case i's outcome
    and ``samples[i]`` its samples (as many as it has rows: ``samples`` of shape (n, 0,
    :data:`SAMPLE_COLUMNS`) records none).

    Inputs are 2-D float arrays of the NamedTuples' fields in order (bools and ints as floats);
    ``out`` has :data:`OUTCOME_COLUMNS` columns. One entry point, not one with and one without
    samples: numba compiles (and inlines) the whole closed loop once per entry point.
    """
    for i in range(constants.shape[0]):
        outcome = run_case(constants_from_row(constants[i]), law_from_row(laws[i]),
                           law_state_from_row(law_states[i]), potentiometer_from_row(pots[i]),
                           plan_from_row(plans[i]), samples[i])
        outcome_row(outcome, out[i])
