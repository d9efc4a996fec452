"""Files the package installs besides code: launch_scripts/ links, the RViz and Foxglove layouts.

- ``launch_scripts/`` (the repository's top level, fixed by the design card) holds only relative
  links to the launch files and scenarios inside ``src/edt_tether``, one for each, so that a build
  of the package alone installs the same files the repository shows.
- The viewer layouts name the topics, types and frame of :mod:`edt_tether.nodes.standard_messages`
  and a QoS that matches its publishers.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import yaml
from edt_tether.nodes import standard_messages as sm
from edt_tether.viz import ORBITAL_FRAME
from geometry_msgs.msg import PointStamped
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

REPO = Path(__file__).resolve().parents[2]
PACKAGE = REPO / "src" / "edt_tether"
MARKER_TOPIC = "/" + sm.TETHER_MARKER_TOPIC
POSITION_TOPIC = "/" + sm.SUBSATELLITE_POSITION_TOPIC


def test_launch_scripts_links_every_launch_file_and_scenario_of_the_package() -> None:
    shipped = sorted(PACKAGE.glob("launch/*.launch.py")) + sorted(PACKAGE.glob("scenarios/*.yaml"))
    entries = sorted((REPO / "launch_scripts").iterdir())
    assert [p.name for p in entries] == sorted(p.name for p in shipped)
    for entry in entries:
        assert entry.is_symlink(), f"{entry.name} must be a link into src/edt_tether, not a copy"
        target = os.readlink(entry)
        assert not os.path.isabs(target), target
        assert entry.resolve() in shipped, f"{entry.name} -> {target}"


def _rviz_displays() -> tuple[dict, dict[str, dict]]:
    config = yaml.safe_load((PACKAGE / "rviz" / "edt_tether.rviz").read_text(encoding="utf-8"))
    manager = config["Visualization Manager"]
    return manager, {d["Class"]: d for d in manager["Displays"]}


def test_rviz_config_shows_the_marker_and_the_point_in_the_orbital_frame() -> None:
    manager, displays = _rviz_displays()
    assert manager["Global Options"]["Fixed Frame"] == ORBITAL_FRAME
    marker = displays["rviz_default_plugins/Marker"]
    point = displays["rviz_default_plugins/PointStamped"]
    assert marker["Topic"]["Value"] == MARKER_TOPIC and marker["Namespaces"] == {sm.MARKER_NAMESPACE: True}
    assert point["Topic"]["Value"] == POSITION_TOPIC
    for display in (marker, point):
        assert display["Enabled"] is True
        # a reliable reader needs a reliable writer; a volatile reader matches any writer
        reliable = display["Topic"]["Reliability Policy"] == "Reliable"
        assert not reliable or sm.VIEWER_QOS.reliability == ReliabilityPolicy.RELIABLE
        assert display["Topic"]["Durability Policy"] == "Volatile"
    assert sm.VIEWER_QOS.durability == DurabilityPolicy.VOLATILE


def _panel_ids(tree) -> list[str]:
    if isinstance(tree, str):
        return [tree]
    return _panel_ids(tree["first"]) + _panel_ids(tree["second"])


def test_foxglove_layout_draws_the_marker_and_plots_the_position() -> None:
    layout = json.loads((PACKAGE / "foxglove" / "edt_tether.json").read_text(encoding="utf-8"))
    panels = layout["configById"]
    assert sorted(_panel_ids(layout["layout"])) == sorted(panels)
    three_d = panels["3D!edt_tether"]
    assert three_d["followTf"] == ORBITAL_FRAME
    assert three_d["layers"]["edt-grid"]["frameId"] == ORBITAL_FRAME
    assert three_d["topics"] == {MARKER_TOPIC: {"visible": True}}
    fields = PointStamped.get_fields_and_field_types()
    paths = [path["value"] for panel in panels.values() if "paths" in panel for path in panel["paths"]]
    paths.append(panels["Plot!edt_trajectory"]["xAxisPath"]["value"])
    assert sorted(set(paths)) == [POSITION_TOPIC + ".point.x", POSITION_TOPIC + ".point.y"]
    assert fields["point"] == "geometry_msgs/Point"
