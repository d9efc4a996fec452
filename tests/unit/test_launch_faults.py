"""The ``launch:`` plan of a scenario file (supervision, scheduled faults) and what the
launcher does with samples of a run with gaps: all without ROS processes."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
from edt_tether.model.errors import ParameterError
from edt_tether.scenario import Scenario, build
from edt_tether.tools import launch_cli, launcher
from edt_tether.tools.faults import (
    InjectFault,
    KillFault,
    LaunchPlan,
    parse_kill,
    plan_from_dict,
)

REPO = Path(__file__).resolve().parents[2]


def test_plan_from_the_restart_scenario_file() -> None:
    scenario, plan = launcher.load_launch_file(REPO / "launch_scripts" / "fig8_controller_restart.yaml")
    assert scenario == Scenario()  # the file's scenario keys are the Fig. 8 defaults
    assert plan.on_node_exit == "respawn" and plan.max_respawns == 3
    assert plan.kills == (KillFault("controller_node", 10000.0, "SIGKILL"),)
    assert plan.parameters == {"plant_node": {"lockstep_timeout_s": 0.5}}
    assert plan.faulty
    # edt simulate's loader ignores the launch: mapping
    assert launcher.load_scenario(REPO / "launch_scripts" / "fig8_controller_restart.yaml") == Scenario()


def test_default_plan_is_a_plain_run() -> None:
    plan = plan_from_dict(None)
    assert plan == LaunchPlan()
    assert not plan.faulty and plan.remaps("controller_node") == []
    assert plan.observed_topic("/edt/tether_state") == "edt/tether_state"
    assert [plan.observer_count(name, 2) for name in launcher.NODE_NAMES] == [2, 2, 2]


def test_injection_remaps_the_publisher_and_the_observer_reads_the_true_state() -> None:
    plan = plan_from_dict({"faults": [
        {"inject": "/edt/tether_state", "parameters": {"noise_std": {"x_m": 5.0}, "seed": 3}},
        {"inject": "/edt/actuator_state", "parameters": {"freeze_from_step": 100}}]})
    # relative names: the remaps and the observer's topics resolve in the run's namespace
    assert plan.remaps("plant_node") == ["-r", "edt/tether_state:=edt/tether_state_raw"]
    assert plan.remaps("actuator_node") == ["-r", "edt/actuator_state:=edt/actuator_state_raw"]
    assert plan.remaps("controller_node") == []
    assert plan.observed_topic("/edt/tether_state") == "edt/tether_state_raw"
    assert plan.observed_topic("edt/actuator_state") == "edt/actuator_state"
    # The injected actuator's raw writer has no launcher observer (the recorder, if any); the
    # plant's raw state is what the observer reads.
    assert [plan.observer_count(name, 1) for name in launcher.NODE_NAMES] == [1, 1, 0]
    assert [plan.observer_count(name, 2) for name in launcher.NODE_NAMES] == [2, 2, 1]
    state = plan.injections[0]
    assert state.namespace == "inject/tether_state"
    assert state.node_parameters() == {"input_topic": "edt/tether_state_raw",
                                       "output_topic": "edt/tether_state", "observer_count": 0,
                                       "noise_std": {"x_m": 5.0}, "seed": 3}
    # The injected state is read by the controller and a recorder; the observer reads the raw one.
    assert state.node_parameters(2)["observer_count"] == 1
    assert plan.injections[1].node_parameters(2)["observer_count"] == 2


@pytest.mark.parametrize(("launch", "words"), [
    ({"on_node_exit": "restart"}, "on_node_exit = 'restart' must be one of stop, respawn"),
    ({"max_respawns": -1}, "max_respawns = -1 must be an integer in [0, 100]"),
    ({"max_respawns": 2.5}, "max_respawns = 2.5 must be an integer"),
    ({"respawn": True}, "launch: unknown key(s) respawn"),
    ({"parameters": {"plant": {}}}, "unknown node(s) plant"),
    ({"parameters": [1]}, "launch.parameters must be a mapping"),
    ({"faults": [{"kill": "controller_node"}]}, "launch.faults[0]: a kill takes 'kill', 'at_s'"),
    ({"faults": [{"kill": "edt_launcher", "at_s": 1.0}]}, "launch.faults[0]: kill: node 'edt_launcher'"),
    ({"faults": [{"kill": "plant_node", "at_s": -5.0}]}, "at_s = -5.0 must be a finite sim time >= 0 s"),
    ({"faults": [{"kill": "plant_node", "at_s": math.nan}]}, "at_s = nan must be a finite sim time"),
    ({"faults": [{"kill": "plant_node", "at_s": 1.0, "signal": "SIGHUP"}]}, "signal 'SIGHUP' must be one of"),
    ({"faults": [{"kill": "plant_node", "inject": "/edt/tether_state", "at_s": 1}]}, "exactly one of"),
    ({"faults": [{"inject": "/clock"}]}, "launch.faults[0]: inject: topic '/clock' must be one of"),
    ({"faults": [{"inject": "/edt/actuator_state", "parameters": {"output_topic": "/x"}}]},
     "output_topic are set by the launcher"),
    ({"faults": [{"inject": "/edt/actuator_state"}, {"inject": "/edt/actuator_state"}]},
     "one injector per topic; /edt/actuator_state given more than once"),
    ({"faults": "kill"}, "launch.faults must be a list"),
    ("respawn", "launch: must be a mapping"),
])
def test_bad_plans_are_refused_naming_the_key(launch, words: str) -> None:
    with pytest.raises(ParameterError) as error:
        plan_from_dict(launch)
    assert words in str(error.value)


def test_a_bad_launch_mapping_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("controller: fl\nlaunch:\n  on_node_exit: never\n", encoding="utf-8")
    with pytest.raises(ParameterError, match=r"scenario file .*bad.yaml: on_node_exit = 'never'"):
        launcher.load_launch_file(path)


def test_parse_kill() -> None:
    assert parse_kill("controller_node@10000") == KillFault("controller_node", 10000.0)
    assert parse_kill("actuator_node@2.5e3:SIGTERM").signum == signal.SIGTERM
    for text, words in (("controller_node", "expected NODE@SIM_TIME"),
                        ("controller_node@soon", "sim time 'soon' is not a number"),
                        ("controller_node@-1", "at_s = -1.0 must be")):
        with pytest.raises(ParameterError, match=words):
            parse_kill(text)


def test_edt_launch_refuses_a_bad_kill_with_exit_2(capsys) -> None:
    assert launch_cli.main(["--kill", "controller_node@later"]) == launcher.EXIT_USAGE
    assert "--kill 'controller_node@later': sim time 'later' is not a number" in capsys.readouterr().err


@pytest.mark.parametrize("module", ["edt_tether.tools.launcher", "edt_tether.tools.launch_cli"])
def test_python_m_of_the_launcher_modules_is_edt_launch(module: str) -> None:
    done = subprocess.run([sys.executable, "-m", module, "--kill", "controller_node@later"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == launcher.EXIT_USAGE
    assert ("edt launch: error: --kill 'controller_node@later': sim time 'later' is not a number"
            in done.stderr)


def test_inject_fault_checks_its_parameters_type() -> None:
    with pytest.raises(ParameterError, match="parameters must be a mapping"):
        InjectFault("/edt/actuator_state", [1, 2])  # type: ignore[arg-type]


def _observer_with(steps_with_command: set[int], states: range, state_res_u: dict[int, float]):
    observer = SimpleNamespace(states={}, commands={}, applied={}, state_res_u=state_res_u,
                               diagnostics={}, first_state_wall=None, last_applied_wall=0.0)
    observer.counter = lambda node, key, default=0: default
    observer.value = lambda node, key: None  # no /diagnostics value reported
    for step in states:
        observer.states[step] = (float(step), 0.0, -1.0, 0.0)
        if step in steps_with_command:
            observer.commands[step] = (20.0 + step, 2, 1.0, 0.0)
            observer.applied[step] = 20.0 + step
    return observer


def test_fill_gaps_records_a_killed_controllers_steps_as_nan_commands() -> None:
    setup = build(Scenario(duration_s=60.0))
    # steps 0-5; no command for 2 and 3 (controller away); the plant held 21 ohm over steps 2, 3
    # (state 3 and 4 report it) and the late actuator state of step 3 says 23 ohm
    with_command = {0, 1, 4, 5}
    res_u = {1: 20.0, 2: 21.0, 3: 21.0, 4: 21.0, 5: 24.0}
    observer = _observer_with(with_command, range(6), res_u)
    observer.applied[3] = 23.0
    result, missing, first = launcher._fill_result(observer, setup, None, contiguous=True, fill_gaps=True)
    assert result.time_s == [0.0, 10.0, 20.0, 30.0, 40.0, 50.0]
    assert (missing, first) == (2, 2)
    commanded = result.res_u_commanded_ohm
    assert commanded[:2] == [20.0, 21.0] and commanded[4:] == [24.0, 25.0]
    assert math.isnan(commanded[2]) and math.isnan(commanded[3]) and math.isnan(result.x_ref_m[2])
    # applied: what the next state says the plant integrated (step 3: 21, not the late 23);
    # the last step has no next state and keeps its actuator state's 25
    assert result.res_u_applied_ohm == [20.0, 21.0, 21.0, 21.0, 24.0, 25.0]
    assert result.summary()["res_u_commanded_min_ohm"] == 20.0  # NaN commands do not count


def test_without_fill_gaps_lockstep_stops_at_the_first_gap() -> None:
    setup = build(Scenario(duration_s=60.0))
    observer = _observer_with({0, 1, 4, 5}, range(6), {})
    result, missing, first = launcher._fill_result(observer, setup, None, contiguous=True)
    assert result.time_s == [0.0, 10.0] and (missing, first) == (4, 2)


@pytest.mark.parametrize("path", sorted((REPO / "launch_scripts").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_scenario_file_loads(path: Path) -> None:
    scenario, plan = launcher.load_launch_file(path)
    assert isinstance(scenario, Scenario) and isinstance(plan, LaunchPlan)


def test_shipped_fault_scenarios_schedule_what_they_say() -> None:
    _, stuck = launcher.load_launch_file(REPO / "launch_scripts" / "fig8_stuck_actuator.yaml")
    assert stuck.injections == (InjectFault("/edt/actuator_state", {"freeze_from_step": 1000}),)
    _, drop = launcher.load_launch_file(REPO / "launch_scripts" / "fig8_command_drop.yaml")
    assert drop.injections == (InjectFault("/edt/resistance_command", {"drop_fraction": 0.1, "seed": 7}),)
    assert drop.remaps("controller_node") == ["-r", "edt/resistance_command:=edt/resistance_command_raw"]


def _watch(processes, newest_step: int) -> launcher._Supervision:
    plan = LaunchPlan(on_node_exit="respawn", kills=(KillFault("controller_node", 500.0),))
    said: list[str] = []
    return launcher._Supervision(SimpleNamespace(newest_step=newest_step), processes, [], 10.0, plan, 5.0,
                                 {}, Path("."), 0.0, said.append, [])


def test_a_kill_due_for_a_node_that_exited_just_before_it_is_skipped_not_raised() -> None:
    # a process that has exited and been reaped: its group is gone, killpg raises ProcessLookupError
    popen = subprocess.Popen([sys.executable, "-c", "pass"], start_new_session=True)
    popen.wait()
    gone = SimpleNamespace(name="controller_node", returncode=None, popen=popen)  # not polled yet
    watch = _watch([gone], newest_step=50)
    watch.fire_due_kills()
    assert watch.events == [] and watch.killed == {}
    # and a kill is due once: the step at or after 500 s is 50
    assert not watch.kills


def test_a_due_kill_is_sent_to_the_nodes_group_and_named_in_the_events() -> None:
    popen = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"], start_new_session=True)
    try:
        node = SimpleNamespace(name="controller_node", returncode=None, popen=popen)
        watch = _watch([node], newest_step=49)
        watch.fire_due_kills()
        assert watch.events == [] and popen.poll() is None  # step 49 < 50: not due yet
        watch.observer.newest_step = 50
        watch.fire_due_kills()
        assert popen.wait(timeout=10) == -signal.SIGKILL
        assert watch.killed == {"controller_node": 500.0}
        assert len(watch.events) == 1 and watch.events[0].startswith("t = 500 s (wall ")
        assert (f"killed controller_node (pid {popen.pid}) with SIGKILL, as scheduled for t = 500 s"
                in watch.events[0])
    finally:
        if popen.poll() is None:
            popen.kill()
            popen.wait()
