"""`edt echo` and `edt topics` as processes against messages the test publishes (issue 4).

- A TetherState published once (reliable, transient-local, as the plant does): ``--once``
  prints exactly the expected ``field: value`` lines, nested header indented, then ``---``;
  ``--csv --count 2`` prints the two rows (``--csv-header``: the flattened names first);
  ``--field`` prints one field, a value or a sub-message; a TYPE given on the command line is
  used, one that differs from the publishers' refused; ``--qos-reliability reliable`` against
  a best-effort publisher matches nothing and says so on stderr.
- A DiagnosticArray published best-effort and volatile: echo must pick a best-effort reader to
  match at all, and prints the nested sequences like ``ros2 topic echo``.
- ``edt topics -v``: each topic's type and counts, and the endpoints' node and QoS; without
  ``--wait`` the same list once the graph has settled, and no warning.
- A topic that never appears, and one whose publisher never writes: exit status 4 and one
  line naming the topic.

The expected texts are written out by hand here from ros2cli's documented formats
(``ros2 topic echo``: rosidl_runtime_py's message_to_yaml, blocks ending in ``---``;
message_to_csv, comma-joined ``str`` of each leaf in .msg order, no header, an empty sequence
as one empty value; ``--field``: a non-message value printed, then ``---``), except ``level: 2``
where ros2 prints the byte ``"\\x02"`` (and ``b'\\x02'`` in CSV).
"""

from __future__ import annotations

import io
import re
import subprocess
import sys

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from edt_interfaces.msg import ActuatorState, TetherState
from edt_tether.cli import main as edt_main
from edt_tether.nodes.common import ACTUATOR_STATE_TOPIC, LOOP_QOS, TETHER_STATE_TOPIC
from edt_tether.tools.echo import CsvPrinter, csv_line, field_path, flatten, message_fields, message_yaml
from edt_tether.tools.graph import Endpoint, GraphError, matching_qos
from geometry_msgs.msg import PoseWithCovariance
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from system_harness import START_TIMEOUT_S, NodeProcess, RosTestBed

#: Wall time allowed to an `edt` process (start-up of Python + rclpy on a loaded machine).
PROCESS_TIMEOUT_S = 60.0
BEST_EFFORT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                             reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)

FIRST_STATE_YAML = """\
header:
  stamp:
    sec: 30
    nanosec: 0
  frame_id: orbital
x_m: -1234.5
y_m: 250.25
x_dot_m_s: 0.001
y_dot_m_s: -2.5e-05
tension_n: 0.0625
current_a: 0.75
emf_v: 35.5
alpha_rad: 0.0125
radius_of_curvature_m: 200000.0
res_total_ohm: 53.5
res_u_ohm: 10.0
step: 3
status: 1
status_message: tension near yield
---
"""
CSV_HEADER = ("header.stamp.sec,header.stamp.nanosec,header.frame_id,x_m,y_m,x_dot_m_s,y_dot_m_s,tension_n,"
              "current_a,emf_v,alpha_rad,radius_of_curvature_m,res_total_ohm,res_u_ohm,step,status,"
              "status_message")
CSV_ROWS = ("30,0,orbital,-1234.5,250.25,0.001,-2.5e-05,0.0625,0.75,35.5,0.0125,200000.0,53.5,10.0,3,1,"
            "tension near yield",
            "40,500000000,orbital,-1234.0,250.5,0.001,-2.5e-05,0.0625,0.75,35.5,0.0125,200000.0,53.5,10.0,4,0,")
DIAGNOSTICS_YAML = """\
header:
  stamp:
    sec: 7
    nanosec: 250
  frame_id: ''
status:
- level: 2
  name: actuator_node
  message: 'rejected_commands: res_u_ohm = nan is not finite'
  hardware_id: edt
  values:
  - key: rejected_commands
    value: '1'
  - key: step
    value: ''
- level: 0
  name: other
  message: ok
  hardware_id: ''
  values: []
---
"""


def _state(step: int, x_m: float, y_m: float, stamp_ns: int, status: int, status_message: str) -> TetherState:
    msg = TetherState(x_m=x_m, y_m=y_m, x_dot_m_s=0.001, y_dot_m_s=-2.5e-5, tension_n=0.0625, current_a=0.75,
                      emf_v=35.5, alpha_rad=0.0125, radius_of_curvature_m=2.0e5, res_total_ohm=53.5,
                      res_u_ohm=10.0, step=step, status=status, status_message=status_message)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.header.frame_id = "orbital"
    return msg


def _edt(bed: RosTestBed, name: str, *args: str) -> NodeProcess:
    return bed.processes.start(name, [sys.executable, "-m", "edt_tether.cli", *args])


def _finish(process: NodeProcess) -> tuple[int, str, str]:
    try:
        code = process.popen.wait(PROCESS_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise AssertionError(f"{process.name} still running after {PROCESS_TIMEOUT_S:g} s: "
                             f"{process.stderr_path.read_text(encoding='utf-8')[-2000:]}") from None
    read = (process.stdout_path.read_text(encoding="utf-8"), process.stderr_path.read_text(encoding="utf-8"))
    return code, *read


def test_echo_prints_fields_and_csv_and_topics_lists_types_and_counts(ros) -> None:
    probe = ros.probe()
    states = probe.publisher(TETHER_STATE_TOPIC, TetherState, LOOP_QOS)
    states.publish(_state(3, -1234.5, 250.25, 30_000_000_000, TetherState.STATUS_NEAR_STRAIGHT,
                          "tension near yield"))
    states.publish(_state(4, -1234.0, 250.5, 40_500_000_000, TetherState.STATUS_OK, ""))
    # A second topic with one publisher and one subscriber (the probe's), which no echo reads.
    probe.publisher(ACTUATOR_STATE_TOPIC, ActuatorState, LOOP_QOS)
    probe.record(ACTUATOR_STATE_TOPIC, ActuatorState)

    once = _edt(ros, "echo_once", "echo", TETHER_STATE_TOPIC, "--once", "--timeout", str(START_TIMEOUT_S))
    rows = _edt(ros, "echo_csv", "echo", "edt/tether_state", "--csv", "--count", "2",
                "--timeout", str(START_TIMEOUT_S))
    named = _edt(ros, "echo_csv_header", "echo", "edt/tether_state", "edt_interfaces/TetherState", "--csv",
                 "--csv-header", "--count", "2", "--timeout", str(START_TIMEOUT_S))
    value = _edt(ros, "echo_field", "echo", TETHER_STATE_TOPIC, "--field", "x_m", "--count", "2",
                 "--timeout", str(START_TIMEOUT_S))
    stamp = _edt(ros, "echo_stamp", "echo", TETHER_STATE_TOPIC, "--field", "header.stamp", "--once",
                 "--timeout", str(START_TIMEOUT_S))
    wrong = _edt(ros, "echo_wrong_type", "echo", TETHER_STATE_TOPIC, "edt_interfaces/msg/ActuatorState",
                 "--once", "--timeout", str(START_TIMEOUT_S))

    code, out, err = _finish(once)
    assert (code, err) == (0, "")
    assert out == FIRST_STATE_YAML
    code, out, err = _finish(rows)
    assert (code, err) == (0, "")
    assert out.splitlines() == list(CSV_ROWS)
    code, out, err = _finish(named)
    assert (code, err) == (0, "")
    assert out.splitlines() == [CSV_HEADER, *CSV_ROWS]
    code, out, err = _finish(value)
    assert (code, err, out) == (0, "", "-1234.5\n---\n-1234.0\n---\n")
    code, out, err = _finish(stamp)
    assert (code, err, out) == (0, "", "sec: 30\nnanosec: 0\n---\n")
    code, out, err = _finish(wrong)
    assert (code, out) == (1, "")
    assert err == ("edt echo: error: topic /edt/tether_state is published as edt_interfaces/msg/TetherState, "
                   "not edt_interfaces/msg/ActuatorState\n")
    # After the echoes have left the graph; discovery took up to ~2 s on a loaded 2-core machine.
    code, out, err = _finish(_edt(ros, "topics", "topics", "-v", "--wait", "5"))
    assert code == 0, err
    lines = out.splitlines()
    assert re.fullmatch(r"/edt/actuator_state +edt_interfaces/msg/ActuatorState +publishers: 1 "
                        r" subscribers: 1", lines[0]), out
    assert re.fullmatch(r"/edt/tether_state +edt_interfaces/msg/TetherState +publishers: 1  subscribers: 0",
                        lines[3]), out
    assert lines[4] == "    publisher   /system_test_probe  (reliable, transient_local)"
    assert lines[1:3] == ["    publisher   /system_test_probe  (reliable, transient_local)",
                          "    subscriber  /system_test_probe  (reliable, transient_local)"]
    # The tool's own (hidden) node is not listed as an endpoint.
    assert "_edt_" not in out
    # Without --wait: listens until the graph has settled, and prints the same list, no warning.
    code, settled_out, err = _finish(_edt(ros, "topics_settled", "topics", "-v"))
    assert (code, err, settled_out) == (0, "", out)


def test_echo_matches_a_best_effort_publisher_and_prints_nested_sequences(ros) -> None:
    probe = ros.probe()
    array = DiagnosticArray(status=[
        DiagnosticStatus(level=DiagnosticStatus.ERROR, name="actuator_node", hardware_id="edt",
                         message="rejected_commands: res_u_ohm = nan is not finite",
                         values=[KeyValue(key="rejected_commands", value="1"),
                                 KeyValue(key="step", value="")]),
        DiagnosticStatus(level=DiagnosticStatus.OK, name="other", message="ok")])
    array.header.stamp.sec, array.header.stamp.nanosec = 7, 250
    diagnostics = probe.publisher("/edt_test/diagnostics", DiagnosticArray, BEST_EFFORT_QOS)
    # Volatile best effort: only a reader matched at publish time gets a sample, so publish on.
    probe.node.create_timer(0.05, lambda: diagnostics.publish(array))
    probe.publisher("/edt_test/silent", TetherState, LOOP_QOS)

    echo = _edt(ros, "echo_diagnostics", "echo", "/edt_test/diagnostics", "--once",
                "--timeout", str(START_TIMEOUT_S))
    silent = _edt(ros, "echo_silent", "echo", "/edt_test/silent", "--count", "3", "--timeout", "6")
    missing = _edt(ros, "echo_missing", "echo", "/edt_test/nobody", "--timeout", "2")
    forced = _edt(ros, "echo_forced_reliable", "echo", "/edt_test/diagnostics", "--qos-reliability",
                  "reliable", "--once", "--timeout", "6")
    typed = _edt(ros, "echo_typed_best_effort", "echo", "/edt_test/diagnostics",
                 "diagnostic_msgs/msg/DiagnosticArray", "--qos-reliability", "best_effort", "--csv", "--once",
                 "--timeout", str(START_TIMEOUT_S))

    code, out, err = _finish(echo)
    assert (code, err) == (0, "")
    assert out == DIAGNOSTICS_YAML
    code, out, err = _finish(silent)
    assert (code, out) == (4, "")
    assert err == "edt echo: error: received 0 of 3 message(s) on /edt_test/silent within 6 s\n"
    code, out, err = _finish(missing)
    assert (code, out) == (4, "")
    assert err == (f"edt echo: error: topic /edt_test/nobody did not appear on the ROS graph within 2 s "
                   f"(ROS_DOMAIN_ID={ros.domain_id})\n")
    # A reliable reader does not match a best-effort writer: nothing arrives, and echo says why.
    code, out, err = _finish(forced)
    assert (code, out) == (4, "")
    assert err.splitlines() == [
        "edt echo: warning: a publisher of /edt_test/diagnostics offers a QoS this reader cannot match "
        "(policy RELIABILITY); no message of it will arrive",
        "edt echo: error: received 0 of 1 message(s) on /edt_test/diagnostics within 6 s"]
    code, out, err = _finish(typed)
    assert (code, err) == (0, "")
    assert out == DIAGNOSTICS_CSV + "\n"


#: ros2cli's message_to_csv of the DiagnosticArray above, by its rules (byte level as an integer here).
DIAGNOSTICS_CSV = ("7,250,,2,actuator_node,rejected_commands: res_u_ohm = nan is not finite,edt,"
                   "rejected_commands,1,step,,0,other,ok,,")


def _usage_error(capsys, *args: str) -> str:
    with pytest.raises(SystemExit) as exit_info:
        edt_main(["echo", *args])
    assert exit_info.value.code == 2
    return capsys.readouterr().err.strip()


def test_echo_arguments_are_checked_before_any_ros_call(capsys) -> None:
    assert _usage_error(capsys, "/x", "--count", "0") == (
        "edt echo: error: argument --count: must be >= 1, got 0")
    assert _usage_error(capsys, "/x", "--once", "--count", "2") == (
        "edt echo: error: argument --count: not allowed with argument --once")
    assert _usage_error(capsys, "/x", "--timeout", "-1") == (
        "edt echo: error: argument --timeout: must be > 0 s, got -1")
    assert edt_main(["echo", "bad name"]) == 2
    assert capsys.readouterr().err == (
        "edt echo: error: topic 'bad name' is not a valid ROS topic name: topic name must not contain "
        "characters other than alphanumerics, '_', or '/'\n")


def test_csv_prints_a_new_header_when_a_sequence_changes_length() -> None:
    out = io.StringIO()
    printer = CsvPrinter(out, header=True)
    one = DiagnosticArray(status=[DiagnosticStatus(level=DiagnosticStatus.WARN, name="a", message="x, y")])
    two = DiagnosticArray(status=[DiagnosticStatus(name="a"), DiagnosticStatus(name="b")])
    for msg in (one, one, two, DiagnosticArray()):
        printer.write(msg)
    status = ("level", "name", "message", "hardware_id", "values")
    assert out.getvalue().splitlines() == [
        "header.stamp.sec,header.stamp.nanosec,header.frame_id," + ",".join(f"status[0].{k}" for k in status),
        "0,0,,1,a,x, y,,",
        "0,0,,1,a,x, y,,",
        "header.stamp.sec,header.stamp.nanosec,header.frame_id,"
        + ",".join(f"status[{i}].{k}" for i in (0, 1) for k in status),
        "0,0,,0,a,,,,0,b,,,",
        "header.stamp.sec,header.stamp.nanosec,header.frame_id,status",
        "0,0,,",
    ]


def test_csv_line_is_ros2clis_message_to_csv() -> None:
    # message_to_csv: str() of each leaf, joined by ','; a nested message's fields in place; an
    # empty sequence as ''; bool as True/False; no quoting of strings.
    pose = PoseWithCovariance()
    pose.pose.position.x, pose.pose.orientation.w = -0.5, 1.0
    assert csv_line(pose) == "-0.5,0.0,0.0,0.0,0.0,0.0,1.0," + ",".join(["0.0"] * 36)
    from std_msgs.msg import Bool, Float64MultiArray, MultiArrayDimension
    assert csv_line(Bool(data=True)) == "True"
    array = Float64MultiArray(data=[1.25, -3e-07])
    array.layout.dim = [MultiArrayDimension(label="t", size=2, stride=2)]
    assert csv_line(array) == "t,2,2,0,1.25,-3e-07"
    assert csv_line(Float64MultiArray()) == ",0,"


def test_field_is_checked_against_the_type() -> None:
    assert field_path(TetherState, "header.stamp.sec") == ["header", "stamp", "sec"]
    with pytest.raises(GraphError, match=r"^argument --field: header has no field 'stamps' \(fields: stamp, "
                       r"frame_id\)$") as error:
        field_path(TetherState, "header.stamps")
    assert error.value.exit_code == 2
    with pytest.raises(GraphError, match=r"x_m has no field 'y' \(fields: none: it is not a message\)"):
        field_path(TetherState, "x_m.y")


def test_fixed_arrays_print_as_yaml_lists_and_csv_columns() -> None:
    msg = PoseWithCovariance()
    msg.pose.position.x = 1.5
    msg.covariance[0] = 0.25
    msg.covariance[35] = -1.0
    text = message_yaml(msg)
    lines = text.splitlines()
    assert lines[:11] == ["pose:", "  position:", "    x: 1.5", "    y: 0.0", "    z: 0.0", "  orientation:",
                          "    x: 0.0", "    y: 0.0", "    z: 0.0", "    w: 1.0", "covariance:"]
    assert lines[11:] == ["- 0.25", *["- 0.0"] * 34, "- -1.0"]
    columns = dict(flatten(message_fields(msg)))
    assert (columns["covariance[0]"], columns["covariance[35]"], len(columns)) == (0.25, -1.0, 7 + 36)


def test_reader_qos_is_the_strongest_every_publisher_offers() -> None:
    plant = Endpoint("/plant_node", "t", reliable=True, transient_local=True)
    echo = Endpoint("/other", "t", reliable=False, transient_local=False)
    strong = matching_qos([plant], 10)
    assert (strong.reliability, strong.durability, strong.depth) == (
        ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL, 10)
    weak = matching_qos([plant, echo], 10)
    assert (weak.reliability, weak.durability) == (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
