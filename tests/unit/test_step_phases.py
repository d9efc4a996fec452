"""The closed-loop step's phases without rclpy (edt_tether.loop, issue 12 "Thin nodes").

``simulate()`` composes them with :func:`run_steps`; the controller, actuator and plant nodes
call the same objects for their own phase. Fakes here record what is called and when.
"""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
from edt_tether.actuator import Potentiometer, PotentiometerConfig
from edt_tether.control.base import ControlMode, ControlOutput
from edt_tether.loop import ControlPhase, PlantPhase, run_steps
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import StraightTetherError, ZeroCurrentError
from edt_tether.model.plant import TetherPlant

PERIOD_S = 10.0


class ScriptedLaw:
    """Commands 5 ohm, except at the times in ``raise_at`` (StraightTetherError) or ``nan_at``."""

    def __init__(self, events: list[str], raise_at: float = math.inf, nan_at: float = math.inf) -> None:
        self.events, self.raise_at, self.nan_at = events, raise_at, nan_at

    def command(self, time_s: float, state) -> ControlOutput:
        self.events.append(f"law {time_s:g}")
        if time_s == self.raise_at:
            raise StraightTetherError("tension 9e3 N needed, above the yield load")
        res_u = math.nan if time_s == self.nan_at else 5.0
        return ControlOutput(res_u, ControlMode.LINEAR, state[0], 0.0)


class ScriptedActuator:
    def __init__(self, events: list[str]) -> None:
        self.events = events
        self.inner = Potentiometer(PotentiometerConfig.ideal(), 0.0)

    def update(self, command_ohm: float, dt_s: float):
        self.events.append(f"actuate {command_ohm:g} {dt_s:g}")
        return self.inner.update(command_ohm, dt_s)


class ScriptedPlant:
    """Moves x by 1 m per period; raises ZeroCurrentError on the period starting at ``raise_at``."""

    def __init__(self, events: list[str], raise_at: float = math.inf) -> None:
        self.events, self.raise_at = events, raise_at
        self.state = (0.0, 0.0, 0.0, 0.0)
        self.time_s = 0.0

    def advance(self, res_total_ohm: float, duration_s: float):
        self.events.append(f"plant {res_total_ohm:g} {duration_s:g}")
        if self.time_s == self.raise_at:
            raise ZeroCurrentError("|I| = 1e-08 A below the floor")
        self.time_s += duration_s
        self.state = (self.state[0] + 1.0, 0.0, 0.0, 0.0)
        return self.state


def _run(steps: int, law_raise_at: float = math.inf, plant_raise_at: float = math.inf,
         divergence_error_m: float = 1.0e9, nan_at: float = math.inf):
    events: list[str] = []
    samples: list[tuple] = []
    control = ControlPhase(ScriptedLaw(events, law_raise_at, nan_at), 0.0, 0.0, divergence_error_m)
    plant = PlantPhase(ScriptedPlant(events, plant_raise_at), 0.5, PERIOD_S)

    def record(time_s, state, command, applied) -> None:
        events.append(f"record {time_s:g}")
        samples.append((time_s, state, command.res_u_ohm, applied))

    failure = run_steps(control, ScriptedActuator(events), plant, steps, record)
    return failure, events, samples, plant


def test_a_step_is_law_actuator_sample_plant_and_the_last_step_does_not_integrate() -> None:
    failure, events, samples, plant = _run(steps=2)
    assert failure is None
    assert events == ["law 0", "actuate 5 10", "record 0", "plant 5.5 10",
                      "law 10", "actuate 5 10", "record 10", "plant 5.5 10",
                      "law 20", "actuate 5 10", "record 20"]
    assert [sample[0] for sample in samples] == [0.0, 10.0, 20.0]
    assert [sample[1][0] for sample in samples] == [0.0, 1.0, 2.0]  # Z_k of each sample
    assert plant.plant.state[0] == 2.0


def test_a_law_event_ends_the_run_with_the_samples_before_it() -> None:
    failure, events, samples, _ = _run(steps=5, law_raise_at=20.0)
    assert failure == "controller at t = 20 s: tension 9e3 N needed, above the yield load"
    assert [sample[0] for sample in samples] == [0.0, 10.0]
    assert events[-1] == "law 20"  # neither the actuator nor the plant ran at step 2


def test_a_non_finite_command_ends_the_run_before_the_actuator() -> None:
    failure, events, samples, _ = _run(steps=5, nan_at=10.0)
    assert failure == "controller at t = 10 s: the law returned Res_u = nan"
    assert len(samples) == 1 and events[-1] == "law 10"


def test_a_plant_event_ends_the_run_after_the_sample_of_its_step() -> None:
    failure, events, samples, plant = _run(steps=5, plant_raise_at=20.0)
    assert failure == "plant at t = 20 s: ZeroCurrentError: |I| = 1e-08 A below the floor"
    assert [sample[0] for sample in samples] == [0.0, 10.0, 20.0]
    assert events[-2:] == ["record 20", "plant 5.5 10"]
    assert plant.plant.state[0] == 2.0  # Z_2: the failed period changed nothing


def test_divergence_is_checked_first_with_the_limit_from_the_first_state() -> None:
    # x moves 1 m per period away from the target at x = 0: the limit is 0 m + 1.5 m
    failure, events, samples, _ = _run(steps=5, divergence_error_m=1.5)
    assert failure == "diverged: A is more than 2 m from the target equilibrium at t = 20 s"
    assert [sample[0] for sample in samples] == [0.0, 10.0]
    assert events[-1] == "plant 5.5 10"  # step 2 ended before its law


def test_a_held_state_skips_the_law_but_not_the_divergence_rule() -> None:
    events: list[str] = []
    control = ControlPhase(ScriptedLaw(events), 100.0, 0.0, 10.0)
    assert control.step(0.0, (0.0, 0.0, 0.0, 0.0), hold=True) is None
    assert control.limit_m == 110.0 and events == []
    assert control.step(10.0, (-15.0, 0.0, 0.0, 0.0), hold=True) == (
        "diverged: A is more than 110 m from the target equilibrium at t = 10 s")
    assert control.step(20.0, (5.0, 0.0, 0.0, 0.0)).res_u_ohm == 5.0 and events == ["law 20"]


def test_an_explicit_divergence_limit_is_kept() -> None:
    control = ControlPhase(ScriptedLaw([]), 0.0, 0.0, 1.0, limit_m=50.0)
    assert isinstance(control.step(0.0, (40.0, 0.0, 0.0, 0.0)), ControlOutput)
    assert control.limit_m == 50.0


def test_a_real_plant_event_leaves_the_state_at_z_k() -> None:
    """Open circuit next to B's orbit circle (zero EMF): ZeroCurrentError inside the period
    (tests/unit/test_plant.py has the numbers); the plant phase says so and keeps Z_k."""
    y = -3000.0
    x_circle = -7671.0e3 + math.sqrt(7671.0e3**2 - y * y)
    start = (x_circle + 2.0, -1.0, y, 0.0)
    plant = TetherPlant(TetherModel(), start)
    phase = PlantPhase(plant, 0.0, PERIOD_S)
    failure = phase.advance(70.0, 1.0e6)
    assert failure is not None and failure.startswith("plant at t = 70 s: ZeroCurrentError: ")
    assert plant.state == start


def test_the_phases_import_without_rclpy() -> None:
    code = "import sys, edt_tether.loop, edt_tether.simulation; print('rclpy' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


@pytest.mark.parametrize("hold", [False, True])
def test_control_phase_on_the_target_returns_a_command_or_none(hold: bool) -> None:
    out = ControlPhase(ScriptedLaw([]), 0.0, 0.0, 1.0).step(0.0, (0.0, 0.0, 0.0, 0.0), hold=hold)
    assert (out is None) if hold else (out.res_u_ohm == 5.0)
