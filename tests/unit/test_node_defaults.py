"""The package defaults a node's executable passes to rcl under the wildcard key (nodes/params.py)."""

from __future__ import annotations

import pytest
from edt_tether.nodes.params import wildcard_defaults_text


@pytest.mark.parametrize(("node_name", "text"), [
    ("plant_node", None),  # config/plant.yaml leaves use_sim_time to rclpy
    ("controller_node", '"/**":\n  ros__parameters:\n    use_sim_time: true\n'),
    ("inject_node", '"/**":\n  ros__parameters:\n    use_sim_time: false\n'),
])
def test_wildcard_defaults_carry_only_what_rclpy_declares_itself(node_name: str, text: str | None) -> None:
    assert wildcard_defaults_text(node_name) == text
