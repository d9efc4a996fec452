"""Law installation of the controller (ROS-free): which law flies which maneuver, and when it changes.

The controller node checks a parameter change with :meth:`LawSwitch.check` (inside the
parameter callback, so an infeasible target or bad poles are refused with the core's
reason), asks for it with :meth:`LawSwitch.request`, and puts it in place at the next state
with :meth:`LawSwitch.install`. docs/ros.md, "controller_node", says what a user sees.

- A change of ``to_res_u_ohm`` or ``to_quadrant`` (:data:`RETARGET_PARAMETERS`), or a Maneuver
  goal, starts a new maneuver: from the current target equilibrium, at the time of the next
  state, with the reference x_Ad(t) starting at that state's x; the divergence limit is taken
  again from that state.
- Any other law setting (``controller``, gains, poles, ``maneuver_time_s``, ...) rebuilds the
  law for the maneuver in progress: same start, start time, reference start and divergence
  limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from edt_tether.loop import ControlPhase
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.equilibria import Equilibrium
from edt_tether.scenario import Scenario, build_controller

#: A change of these starts a new maneuver; other law settings keep the maneuver in progress.
RETARGET_PARAMETERS = ("to_res_u_ohm", "to_quadrant")

#: ``solve(parameter name, res_u_ohm, quadrant, tether)``: the equilibrium, or a ParameterError
#: naming the parameter (:func:`edt_tether.nodes.params.named_equilibrium`).
EquilibriumSolver = Callable[[str, float, int, Any], Equilibrium]


@dataclass
class Law:
    """The law in use and the maneuver it flies."""

    scenario: Scenario
    start: Equilibrium
    target: Equilibrium
    start_time_s: float
    control: ControlPhase
    """Phases 1 and 2 of the step with this law (:class:`edt_tether.loop.ControlPhase`)."""
    reference_start_m: float | None = None
    """Where x_Ad(t) starts; None: at ``start`` (the first maneuver, as simulate() flies it)."""

    @property
    def controller(self) -> Any:
        return self.control.controller


class LawSwitch:
    """The controller's law, the one checked for a parameter change, and the one pending.

    Parameters
    ----------
    solve
        Solves an equilibrium (:data:`EquilibriumSolver`); each (Res_u, quadrant) is solved
        once and kept.
    equilibria
        Equilibria known already (a run plan's), by (Res_u, quadrant).
    """

    def __init__(self, solve: EquilibriumSolver,
                 equilibria: dict[tuple[float, int], Equilibrium] | None = None) -> None:
        self._solve = solve
        self.equilibria: dict[tuple[float, int], Equilibrium] = dict(equilibria or {})
        self.model: TetherModel | None = None
        self.law: Law | None = None
        self._candidate: tuple[Scenario, Equilibrium] | None = None
        self._pending: tuple[Scenario, Equilibrium, bool] | None = None

    def equilibrium(self, name: str, res_u_ohm: float, quadrant: int, scenario: Scenario) -> Equilibrium:
        key = (res_u_ohm, quadrant)
        if key not in self.equilibria:
            self.equilibria[key] = self._solve(name, res_u_ohm, quadrant, scenario.tether)
        return self.equilibria[key]

    def check(self, scenario: Scenario) -> None:
        """Solve the target of ``scenario`` and build its law once, to refuse a bad setting.

        Raises
        ------
        ParameterError
            The core's reason (no equilibrium, bad poles, ...); nothing changes then.
        """
        if self.model is None or self.law is None:
            self.model = TetherModel(scenario.tether)
            start = self.equilibrium("from_res_u_ohm", scenario.from_res_u_ohm, scenario.quadrant, scenario)
        else:
            start = self.law.start
        target = self.equilibrium("to_res_u_ohm", scenario.to_res_u_ohm, scenario.target_quadrant, scenario)
        build_controller(scenario, self.model, start, target, 0.0)
        self._candidate = (scenario, target)

    def begin(self) -> Law:
        """The first law (configure): the checked scenario's maneuver from t = 0."""
        scenario, target = self._candidate
        start = self.equilibrium("from_res_u_ohm", scenario.from_res_u_ohm, scenario.quadrant, scenario)
        self._pending = None
        self.law = Law(scenario, start, target, 0.0, self._control(
            scenario, build_controller(scenario, self.model, start, target, 0.0), target, None))
        return self.law

    def forget(self) -> None:
        """A new configure (after cleanup) starts from the parameters again."""
        self.model = self.law = self._candidate = self._pending = None

    def request(self, changes: dict[str, Any], force_new_maneuver: bool = False) -> bool:
        """The checked scenario replaces the law at the next state; True if that starts a new
        maneuver (``changes`` retarget, or ``force_new_maneuver``)."""
        scenario, target = self._candidate
        # rclpy's set_parameters applies a list one parameter at a time: a retarget pending from
        # an earlier parameter of the same update must survive the later ones.
        new_maneuver = (force_new_maneuver or any(name in changes for name in RETARGET_PARAMETERS)
                        or (self._pending is not None and self._pending[2]))
        self._pending = (scenario, target, new_maneuver)
        return new_maneuver

    @property
    def pending(self) -> bool:
        return self._pending is not None

    def install(self, time_s: float, x_m: float) -> bool:
        """Put the pending law in place at ``time_s`` (a new maneuver's reference starts at
        ``x_m``); returns whether it started a new maneuver."""
        scenario, target, new_maneuver = self._pending
        self._pending = None
        law = self.law
        if new_maneuver:
            start, start_time, reference_start_m, limit_m = law.target, time_s, x_m, None
        else:
            start, start_time, reference_start_m = law.start, law.start_time_s, law.reference_start_m
            limit_m = law.control.limit_m
        controller = build_controller(scenario, self.model, start, target, start_time, reference_start_m)
        self.law = Law(scenario, start, target, start_time,
                       self._control(scenario, controller, target, limit_m), reference_start_m)
        return new_maneuver

    @staticmethod
    def _control(scenario: Scenario, controller: Any, target: Equilibrium,
                 limit_m: float | None) -> ControlPhase:
        return ControlPhase(controller, target.x_m, target.y_m, scenario.divergence_error_m, limit_m)
