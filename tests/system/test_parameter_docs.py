"""docs/ros.md lists every node parameter with its default and range as the node declares it."""

from __future__ import annotations

from pathlib import Path

import pytest
from edt_tether.nodes import actuator_node, controller_node, plant_node
from edt_tether.nodes.params import parameters_markdown

ROS_DOC = Path(__file__).resolve().parents[2] / "docs" / "ros.md"


@pytest.mark.parametrize("module", [plant_node, controller_node, actuator_node], ids=lambda m: m.NODE_NAME)
def test_docs_table_equals_the_declared_parameters(module) -> None:
    table = parameters_markdown(module.NODE_NAME, module.SPECS)
    assert table.count("\n| `") == len(module.SPECS)
    assert table in ROS_DOC.read_text(encoding="utf-8"), (
        f"docs/ros.md is out of date for {module.NODE_NAME}; paste:\n{table}")
