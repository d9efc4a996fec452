"""Whether a closed-loop run settled, and why not: the verdict of an attraction-map cell.

A cell of a domain-of-attraction map (``edt attraction``) and a probe of the scheduled law's
builder are ``edt simulate`` runs of the linear law; their verdict is computed from the run's
summary (the keys of ``edt simulate --json``) alone, so a campaign row, a map cell and an
``edt simulate --initial-offset`` of the same scenario get the same verdict.

Settled: the run reached its duration without a model event or divergence, never asked for a
resistance below the actuator's range (``infeasible_command_count`` 0: with the paper's ideal
actuator, Res_u >= 0 every step, i.e. Res >= Res_i), and ended within
:data:`SETTLE_TOLERANCE_M` of the target equilibrium.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

#: A run has settled when A ends this close to the target equilibrium (m).
SETTLE_TOLERANCE_M = 1.0

SETTLED = "settled"
DIVERGED = "diverged"
MODEL_EVENT = "model event"
ACTUATOR_RANGE = "actuator range"
NOT_SETTLED = "not settled"
#: Every kind of verdict, in the order of the maps' legends.
KINDS = (SETTLED, ACTUATOR_RANGE, NOT_SETTLED, DIVERGED, MODEL_EVENT)


class Verdict(NamedTuple):
    """A run's verdict: settled or not, the kind of failure, and its sentence (None if settled)."""

    settled: bool
    kind: str
    sentence: str | None


def verdict(summary: Mapping[str, Any], tolerance_m: float = SETTLE_TOLERANCE_M) -> Verdict:
    """The verdict of a run from its ``edt simulate --json`` summary (see the module docstring)."""
    failure = summary.get("failure")
    if not summary.get("ok", False):
        text = str(failure)
        return Verdict(False, DIVERGED if text.startswith("diverged") else MODEL_EVENT, text)
    infeasible = int(summary["infeasible_command_count"])
    if infeasible:
        return Verdict(False, ACTUATOR_RANGE,
                       f"asked {infeasible} times for Res_u below the actuator's range (lowest "
                       f"{summary['res_u_commanded_min_ohm']:.1f} ohm)")
    error = float(summary["final_error_m"])
    if not error <= tolerance_m:
        return Verdict(False, NOT_SETTLED, f"ended {error:.3g} m from the equilibrium (settled: within "
                                           f"{tolerance_m:g} m)")
    return Verdict(True, SETTLED, None)
