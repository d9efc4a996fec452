"""Diagnostic of ``bench_dds_lockstep.py --replay``: the nodes with the step's numerics replayed.

The benchmark puts this directory first on the nodes' ``PYTHONPATH`` (Python imports
``sitecustomize`` at start-up) and sets ``EDT_BENCH_REPLAY``:

- ``control``: the controller's phases 1-2 (:meth:`edt_tether.loop.ControlPhase.step`: the
  divergence rule and the Eq. (33) law) return the offline Fig. 8 run's output of that step;
- ``all``: the plant's phase 4 (:meth:`edt_tether.loop.PlantPhase.advance`, the RK4 period)
  also sets the offline run's next state instead of integrating.

Everything else of the nodes runs as shipped: messages, checks, diagnostics, executor, DDS.
The trajectory is the offline one bit for bit, so the benchmark's end-state check still holds.
What it answers: how fast the node layer runs when the step's numerical work costs nothing
(a dictionary lookup), i.e. how much of the gap to the relay is the numerics. Never installed
and never used outside the benchmark.
"""

import os

REPLAY_VARIABLE = "EDT_BENCH_REPLAY"

if os.environ.get(REPLAY_VARIABLE) in ("control", "all"):
    from edt_tether.scenario import Scenario
    from edt_tether.simulation import simulate

    from edt_tether import loop

    _period_s = Scenario().control_period_s
    _outputs = {}
    _real_step = loop.ControlPhase.step

    def _recording_step(self, time_s, state, hold=False):
        out = _real_step(self, time_s, state, hold)
        _outputs[round(time_s / _period_s)] = out
        return out

    loop.ControlPhase.step = _recording_step
    _states = dict(enumerate(simulate(Scenario()).states))

    def _replayed_step(self, time_s, state, hold=False):
        return _outputs[round(time_s / _period_s)]

    def _replayed_advance(self, time_s, res_u_applied_ohm):
        self.plant.state = _states[round(time_s / _period_s) + 1]
        return None

    loop.ControlPhase.step = _replayed_step
    if os.environ[REPLAY_VARIABLE] == "all":
        loop.PlantPhase.advance = _replayed_advance
