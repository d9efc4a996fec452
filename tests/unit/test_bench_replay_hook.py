"""benchmarks/replay_hook: the lockstep benchmark's ``--replay`` diagnostic replays what it says.

The hook replaces the controller's phases 1-2 (mode ``control``), and the plant's RK4 period
too (mode ``all``), by lookups of the offline Fig. 8 run. If it silently stopped replacing them
(a renamed method), the benchmark would print the shipped nodes' rate as the replayed one.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate

HOOK_DIR = Path(__file__).resolve().parents[2] / "benchmarks" / "replay_hook"
#: Runs Fig. 8 offline in a process started with the hook; prints what ran and the trajectory.
PROBE = """
import json
from edt_tether import loop
from edt_tether.scenario import Scenario
from edt_tether.simulation import simulate
result = simulate(Scenario())
print(json.dumps({"step": loop.ControlPhase.step.__name__, "advance": loop.PlantPhase.advance.__name__,
                  "states": result.states, "commanded": result.res_u_commanded_ohm}))
"""


def _probe(mode: str) -> dict:
    env = {**os.environ, "PYTHONPATH": str(HOOK_DIR), "EDT_BENCH_REPLAY": mode}
    done = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                          timeout=120, check=True)
    return json.loads(done.stdout)


@pytest.fixture(scope="module")
def offline():
    return simulate(Scenario())


@pytest.mark.parametrize(("mode", "step", "advance"), [
    ("control", "_replayed_step", "advance"),
    ("all", "_replayed_step", "_replayed_advance"),
    ("off", "step", "advance"),
])
def test_the_hook_replaces_the_phases_of_its_mode_and_keeps_the_offline_trajectory(offline, mode, step,
                                                                                    advance) -> None:
    probe = _probe(mode)
    assert (probe["step"], probe["advance"]) == (step, advance)
    # the replayed run is the offline one bit for bit (JSON round-trips floats exactly)
    assert [tuple(state) for state in probe["states"]] == [tuple(state) for state in offline.states]
    assert probe["commanded"] == offline.res_u_commanded_ohm
