"""Gain-scheduled maneuvers (``controller: scheduled``): a chain of linear laws along the
equilibrium family, ending in the target's linear law (the paper's Sec. IV closing remark:
"once the domain of attraction of the linear controller is characterized, gain scheduling can
be used to perform equilibrium-to-equilibrium maneuvers").

The schedule. Stage 0 is the linear law about the start equilibrium, the last stage the one
about the target; between them, equilibria of the same quadrant's Res_u family. A stage
k + 1 is admitted only if its law is verified to bring A to its own equilibrium from a ball
around stage k's equilibrium: an attraction probe (:func:`entry_radius_m`) runs the law of
k + 1 (``edt simulate`` of ``controller: linear, from_res_u_ohm: Res_u(k), to_res_u_ohm:
Res_u(k + 1)``) from Z*_k at rest and from :data:`PROBE_DIRECTIONS` points on each ring of
:data:`PROBE_RADII_M`; the verified radius is the largest ring out to which every probe settled
(:mod:`edt_tether.control.domain`). The law switches to stage k + 1 once
|p_A - p*_k| + |v_A| / w <= margin x verified radius (``schedule_margin``, default 0.5: the probes
were at rest, the margin leaves room for the rates and for the directions between the probes).
The builder is greedy: from the current stage it tries the target first, then halves the
Res_u step (at most :data:`MAX_HALVINGS` times) until a stage verifies.

The chain runs in :func:`edt_tether.model.kernels.scheduled_command` (interpreted here and in the
ROS controller node, compiled in campaigns); at most ``kernels.MAX_STAGES`` stages. The probes run
on the batch engine (numba); a schedule is a deterministic function of the scenario's keys and
is cached per process (:func:`schedule_for`). Building one costs a few tenths of a second per
probed stage once the compiled kernels are loaded (docs/control.md gives the measured costs).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

from edt_tether.control.base import ControlOutput, control_output
from edt_tether.model import kernels
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.equilibria import Equilibrium
from edt_tether.model.errors import ParameterError

DEFAULT_SCHEDULE_MARGIN = 0.5
#: Rings of the attraction probe around the previous stage's equilibrium (m).
PROBE_RADII_M = (5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)
#: Probes per ring, evenly spaced in angle from +e_r.
PROBE_DIRECTIONS = 8
#: Simulated time of one probe (s): the designed gains' slowest modes (Re ~ -5e-4 1/s) need
#: ln(500) ~ 6 time constants of ~2,000 s to settle from 500 m to 1 m.
PROBE_DURATION_S = 40000.0
#: Halvings of the Res_u step the builder tries before it gives up on a hop.
MAX_HALVINGS = 6


class Stage(NamedTuple):
    """One stage of a schedule: its equilibrium, gain and entry ball (verified radius x margin)."""

    equilibrium: Equilibrium
    gain: tuple[float, float, float, float]
    entry_x_m: float
    entry_y_m: float
    entry_radius_m: float
    verified_radius_m: float

    def settings(self) -> kernels.StageSettings:
        eq, k = self.equilibrium, self.gain
        return kernels.StageSettings(eq.x_m, eq.y_m, eq.res_total_ohm, k[0], k[1], k[2], k[3],
                                     self.entry_x_m, self.entry_y_m, self.entry_radius_m)


def probe_offsets_m(radius_m: float) -> list[tuple[float, float]]:
    """The probe points of one ring, as offsets (dx, dy) from its centre (m)."""
    return [(radius_m * math.cos(2.0 * math.pi * j / PROBE_DIRECTIONS),
             radius_m * math.sin(2.0 * math.pi * j / PROBE_DIRECTIONS)) for j in range(PROBE_DIRECTIONS)]


def probe_scenarios(base, from_res_u_ohm: float, to_res_u_ohm: float) -> list:
    """The probe runs of a hop: the centre, then every ring's points, in order of radius."""
    offsets = [(0.0, 0.0)] + [o for radius in PROBE_RADII_M for o in probe_offsets_m(radius)]
    return [dataclasses.replace(base, controller="linear", from_res_u_ohm=from_res_u_ohm,
                                to_res_u_ohm=to_res_u_ohm, initial_offset_m=offset,
                                initial_velocity_m_s=(0.0, 0.0), duration_s=PROBE_DURATION_S,
                                to_quadrant=None)
            for offset in offsets]


def verified_radius_m(settled: Sequence[bool]) -> float:
    """The largest probe ring out to which every probe settled (0: the centre or the first ring
    failed); ``settled`` in the order of :func:`probe_scenarios`."""
    if not settled[0]:
        return 0.0
    radius = 0.0
    for ring, ring_radius in enumerate(PROBE_RADII_M):
        points = settled[1 + ring * PROBE_DIRECTIONS: 1 + (ring + 1) * PROBE_DIRECTIONS]
        if not all(points):
            break
        radius = ring_radius
    return radius


def entry_radius_m(base, from_res_u_ohm: float, to_res_u_ohm: float) -> float:
    """Verified radius (m) of the law about ``to_res_u_ohm`` around the ``from_res_u_ohm`` equilibrium."""
    from edt_tether.batch import simulate_many
    from edt_tether.control.domain import verdict

    summaries = simulate_many(probe_scenarios(base, from_res_u_ohm, to_res_u_ohm))
    return verified_radius_m([verdict(summary).settled for summary in summaries])


def _probe_base(scenario):
    """The scenario with every key that does not change a probe at its default (the cache key)."""
    from edt_tether.scenario import Scenario

    kept = ("quadrant", "poles_per_s", "linear_gain", "schedule_margin", "actuator", "potentiometer",
            "control_period_s", "substep_s", "divergence_error_m", "tether")
    return Scenario(**{name: getattr(scenario, name) for name in kept})


@functools.lru_cache(maxsize=256)
def _schedule(base, from_res_u_ohm: float, to_res_u_ohm: float) -> tuple[Stage, ...]:
    from edt_tether.model.equilibria import equilibrium_in_quadrant
    from edt_tether.scenario import linear_gain

    quadrant = base.quadrant

    def stage(res_u: float, centre: Equilibrium | None, verified: float) -> Stage:
        eq = equilibrium_in_quadrant(res_u, quadrant, base.tether)
        gain = linear_gain(base, eq)
        if centre is None:
            return Stage(eq, gain, math.nan, math.nan, -math.inf, math.nan)
        return Stage(eq, gain, centre.x_m, centre.y_m, base.schedule_margin * verified, verified)

    stages = [stage(from_res_u_ohm, None, 0.0)]
    current = from_res_u_ohm
    while current != to_res_u_ohm:
        candidate = to_res_u_ohm
        for _ in range(MAX_HALVINGS + 1):
            verified = entry_radius_m(base, current, candidate)
            if verified > 0.0:
                break
            candidate = 0.5 * (current + candidate)
        else:
            raise ParameterError(
                f"controller = 'scheduled': no linear law ({base.linear_gain} gain) verified to take A "
                f"from the Res_u = {current:g} ohm equilibrium toward {to_res_u_ohm:g} ohm (quadrant "
                f"{quadrant}), even {abs(candidate - current) * 2:g} ohm away"
                + ("; try linear_gain = 'designed'" if base.linear_gain == "poles" else ""))
        stages.append(stage(candidate, stages[-1].equilibrium, verified))
        current = candidate
        if len(stages) > kernels.MAX_STAGES:
            raise ParameterError(
                f"controller = 'scheduled': {from_res_u_ohm:g} -> {to_res_u_ohm:g} ohm needs more than "
                f"{kernels.MAX_STAGES} stages ({base.linear_gain} gain, quadrant {quadrant})")
    return tuple(stages)


#: Schedules computed by another process of the run (:mod:`edt_tether.plan`), by
#: :func:`_planned_key`; :func:`schedule_for` takes them instead of probing again.
_PLANNED: dict[tuple, tuple[Stage, ...]] = {}


def _planned_key(scenario, from_res_u_ohm: float, to_res_u_ohm: float) -> tuple:
    return (float(from_res_u_ohm), float(to_res_u_ohm), scenario.quadrant, scenario.linear_gain,
            float(scenario.schedule_margin), tuple(scenario.poles_per_s))


def use_planned_schedule(scenario, stages: tuple[Stage, ...]) -> None:
    """Take ``stages`` (a run plan's, for ``scenario``'s maneuver) for ``schedule_for``."""
    key = _planned_key(scenario, stages[0].equilibrium.res_u_ohm, stages[-1].equilibrium.res_u_ohm)
    _PLANNED[key] = stages


def schedule_for(scenario, start: Equilibrium, target: Equilibrium) -> tuple[Stage, ...]:
    """The stages of ``scenario``'s maneuver start -> target (cached per probe-relevant keys;
    a run plan's schedule, :func:`use_planned_schedule`, if one was given for it).

    Raises
    ------
    ParameterError
        If the maneuver changes quadrant, or no chain of at most ``kernels.MAX_STAGES``
        verified stages exists.
    """
    if start.quadrant != target.quadrant:
        raise ParameterError("controller = 'scheduled' needs the start and target in one quadrant "
                             f"(got {start.quadrant} -> {target.quadrant}): the current vanishes between")
    planned = _PLANNED.get(_planned_key(scenario, start.res_u_ohm, target.res_u_ohm))
    if planned is not None:
        return planned
    return _schedule(_probe_base(scenario), float(start.res_u_ohm), float(target.res_u_ohm))


class ScheduledController:
    """The chain of linear laws of a schedule (:func:`edt_tether.model.kernels.scheduled_command`).

    Parameters
    ----------
    model : the tether model.
    stages : the schedule, 1 .. ``kernels.MAX_STAGES`` stages (the last: the target's law).
    max_current_a : the plasma contactor's current limit |I| <= I_max (default: none).
    """

    def __init__(self, model: TetherModel, stages: Sequence[Stage], max_current_a: float = math.inf) -> None:
        if not 1 <= len(stages) <= kernels.MAX_STAGES:
            raise ParameterError(f"a schedule has 1 .. {kernels.MAX_STAGES} stages, got {len(stages)}")
        self.model = model
        self.stages = tuple(stages)
        target = stages[-1].equilibrium
        settings = [s.settings() for s in stages]
        padded = tuple(settings) + (settings[-1],) * (kernels.MAX_STAGES - len(settings))
        last = settings[-1]
        self.law = kernels.LawSettings(
            kernels.LAW_SCHEDULED, last.gain_x, last.gain_x_dot, last.gain_y, last.gain_y_dot, target.x_m,
            target.y_m, target.res_total_ohm, target.x_m, target.x_m, 1.0, 0.0, 0.0, 0.0, True, math.inf,
            max_current_a, len(stages), padded)
        self.state = kernels.LawState(0.0, math.pi, math.nan, 0)

    @property
    def stage_index(self) -> int:
        """The stage whose law is in use."""
        return self.state.stage_index

    @property
    def switch_time_s(self) -> float | None:
        """Time the last stage (the target's law) took over (None: not yet, or a one-stage chain)."""
        switch = self.state.switch_time_s
        return None if math.isnan(switch) else switch

    def command(self, time_s: float, state: Sequence[float]) -> ControlOutput:
        x, x_dot, y, y_dot = state
        out, self.state = kernels.law_command(self.model.constants, self.law, self.state, time_s, x, x_dot,
                                              y, y_dot)
        return control_output(out)
