"""`edt plot FILE.mcap` on recordings written here with mcap_ros2's writer (not with edt record).

The fixture registers each type's ros2msg schema from the interface packages' own .msg files
(dependencies appended after a line of 80 '=' and ``MSG: pkg/Type``, as rosbag2 does), writes
known values on the three loop topics plus a topic the plot must ignore, and the tests
compare what the plot read with what was written, sample by sample.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from ament_index_python.packages import get_package_share_directory
from edt_tether.cli import main as edt_main
from edt_tether.tools.plot import PlotError, plot_recording
from mcap_ros2.writer import Writer

PERIOD_S = 10.0
STEPS = 60
#: The writer stamps the actuator state of every step but the last.
APPLIED_STEPS = STEPS - 1
SEPARATOR = "=" * 80
#: Type -> its dependencies in the order rosbag2 appends them.
DEPENDENCIES = {
    "edt_interfaces/msg/TetherState": ("std_msgs/msg/Header", "builtin_interfaces/msg/Time"),
    "edt_interfaces/msg/ActuatorState": ("std_msgs/msg/Header", "builtin_interfaces/msg/Time"),
    "edt_interfaces/msg/ResistanceCommand": ("std_msgs/msg/Header", "builtin_interfaces/msg/Time"),
    "rosgraph_msgs/msg/Clock": ("builtin_interfaces/msg/Time",),
}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _msg_text(type_name: str) -> str:
    package, _, name = type_name.split("/")
    return (Path(get_package_share_directory(package)) / "msg" / f"{name}.msg").read_text(encoding="utf-8")


def _schema_text(type_name: str) -> str:
    parts = [_msg_text(type_name)]
    for dependency in DEPENDENCIES[type_name]:
        package, _, name = dependency.split("/")
        parts.append(f"{SEPARATOR}\nMSG: {package}/{name}\n{_msg_text(dependency)}")
    return "\n".join(parts)


def _expected(step: int) -> dict[str, float]:
    """Distinct, exactly representable values per step, so equality can be exact."""
    return {"x_m": -2000.0 + 0.5 * step, "y_m": 400.0 - 0.25 * step, "tension_n": 0.125 + step / 1024.0,
            "res_total_ohm": 53.5 + step, "res_u_applied_ohm": 10.0 + 0.5 * step,
            "res_u_ohm": 10.25 + 0.5 * step}


def _header(step: int) -> dict:
    return {"stamp": {"sec": int(step * PERIOD_S), "nanosec": 0}, "frame_id": "orbital"}


def write_recording(path: Path, chunk_size: int = 1024 * 1024) -> None:
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size)
        schemas = {name: writer.register_msgdef(name, _schema_text(name)) for name in DEPENDENCIES}
        for step in range(STEPS):
            values = _expected(step)
            log_ns = 1_700_000_000_000_000_000 + step * 1_000_000
            writer.write_message("/clock", schemas["rosgraph_msgs/msg/Clock"],
                                 {"clock": _header(step)["stamp"]}, log_time=log_ns)
            writer.write_message("/edt/tether_state", schemas["edt_interfaces/msg/TetherState"], {
                "header": _header(step), "x_m": values["x_m"], "y_m": values["y_m"], "x_dot_m_s": 0.0,
                "y_dot_m_s": 0.0, "tension_n": values["tension_n"], "current_a": 0.5, "emf_v": 20.0,
                "alpha_rad": 0.01, "radius_of_curvature_m": 1.0e5, "res_total_ohm": values["res_total_ohm"],
                "res_u_ohm": values["res_total_ohm"] - 43.5, "step": step, "status": 0,
                "status_message": ""}, log_time=log_ns + 1)
            writer.write_message("/edt/resistance_command", schemas["edt_interfaces/msg/ResistanceCommand"], {
                "header": _header(step), "res_u_ohm": values["res_u_ohm"], "mode": 2, "x_ref_m": -2000.0,
                "x_ref_dot_m_s": 0.0, "step": step}, log_time=log_ns + 2)
            if step < APPLIED_STEPS:
                writer.write_message("/edt/actuator_state", schemas["edt_interfaces/msg/ActuatorState"], {
                    "header": _header(step), "res_u_commanded_ohm": values["res_u_ohm"],
                    "res_u_applied_ohm": values["res_u_applied_ohm"], "range_limited": False,
                    "rate_limited": False, "step": step, "fault": 0, "rejected_command_count": 0},
                    log_time=log_ns + 3)
        writer.finish()


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f"{path} is not a PNG"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def test_plot_reads_every_sample_of_the_three_topics_and_writes_a_png(tmp_path: Path) -> None:
    recording = tmp_path / "run.mcap"
    write_recording(recording)
    out = tmp_path / "run.png"
    series = plot_recording(recording, out)

    assert series.truncated is None
    steps = np.arange(STEPS)
    assert len(series.states) == STEPS
    np.testing.assert_array_equal(series.states.time_s, steps * PERIOD_S)
    for field in ("x_m", "y_m", "tension_n", "res_total_ohm"):
        np.testing.assert_array_equal(series.states.fields[field], [_expected(k)[field] for k in steps])
    assert len(series.commands) == STEPS
    np.testing.assert_array_equal(series.commands.fields["res_u_ohm"],
                                  [_expected(k)["res_u_ohm"] for k in steps])
    assert len(series.applied) == APPLIED_STEPS
    np.testing.assert_array_equal(series.applied.time_s, steps[:APPLIED_STEPS] * PERIOD_S)
    np.testing.assert_array_equal(series.applied.fields["res_u_applied_ohm"],
                                  [_expected(k)["res_u_applied_ohm"] for k in steps[:APPLIED_STEPS]])
    # 7 x 8 in at the report's 90 dpi.
    assert _png_size(out) == (630, 720)


def test_edt_plot_of_a_recording_cut_mid_chunk_plots_the_complete_chunks(tmp_path: Path, capsys) -> None:
    """A killed recorder leaves no summary and a partial last chunk: the rest must still plot."""
    whole = tmp_path / "whole.mcap"
    write_recording(whole, chunk_size=2048)
    data = whole.read_bytes()
    cut = tmp_path / "cut.mcap"
    # 2/5 of the file ends inside the data section (the summary and indexes are the last ~30 %).
    cut.write_bytes(data[: len(data) * 2 // 5])
    out = tmp_path / "cut.png"

    assert edt_main(["plot", str(cut), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "the recording ends early" in captured.err
    series = plot_recording(cut, tmp_path / "again.png")
    assert series.truncated is not None
    read = len(series.states)
    assert 0 < read < STEPS
    assert f"wrote {out} ({read} states" in captured.out
    # What was read is the written prefix, unchanged.
    np.testing.assert_array_equal(series.states.fields["x_m"], [_expected(k)["x_m"] for k in range(read)])
    assert _png_size(out) == (630, 720)


def test_edt_plot_errors_name_the_file(tmp_path: Path, capsys) -> None:
    missing = tmp_path / "missing.mcap"
    assert edt_main(["plot", str(missing)]) == 2
    assert capsys.readouterr().err.strip() == f"edt plot: error: {missing}: no such file"

    no_state = tmp_path / "clock_only.mcap"
    with open(no_state, "wb") as stream:
        writer = Writer(stream)
        schema = writer.register_msgdef("rosgraph_msgs/msg/Clock", _schema_text("rosgraph_msgs/msg/Clock"))
        writer.write_message("/clock", schema, {"clock": {"sec": 1, "nanosec": 0}}, log_time=1)
        writer.finish()
    assert edt_main(["plot", str(no_state)]) == 1
    assert capsys.readouterr().err.strip() == (f"edt plot: error: {no_state} holds no "
                                               "/edt/tether_state message")

    not_mcap = tmp_path / "text.mcap"
    not_mcap.write_text("hello\n", encoding="utf-8")
    with pytest.raises(PlotError, match="is not a readable MCAP file"):
        plot_recording(not_mcap, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_edt_plot_of_a_bag_directory_plots_its_mcap_file(tmp_path: Path, capsys) -> None:
    bag = tmp_path / "run"
    bag.mkdir()
    write_recording(bag / "run_0.mcap")
    (bag / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  version: 9\n  relative_file_paths:\n  - run_0.mcap\n",
        encoding="utf-8")
    series = plot_recording(bag, tmp_path / "run.png")
    assert (len(series.states), len(series.applied)) == (STEPS, APPLIED_STEPS)
    (bag / "run_1.mcap").write_bytes((bag / "run_0.mcap").read_bytes())
    (bag / "metadata.yaml").unlink()
    assert edt_main(["plot", str(bag)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"edt plot: error: {bag} is a bag directory of 2 files (run_0.mcap, run_1.mcap), not of one "
        ".mcap file")
