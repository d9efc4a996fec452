"""`edt topics` prints the graph once it has settled, never a list that may be partial silently.

edt_tether.tools.graph.GraphSettler is fed what discovery showed over (fake) time; the
sequences mimic a loaded machine: topics trickle in, node names arrive after the endpoints.
"""

from __future__ import annotations

import pytest
from edt_tether.tools.graph import EMPTY_SETTLE_S, MAX_WAIT_S, SETTLE_S, GraphSettler


def _run(settler: GraphSettler, views: dict[float, tuple[str, bool]], step_s: float = 0.05) -> float:
    """Feed the view shown at each time until the settler is done; the time it stopped."""
    now, view = settler.start_s, ("", True)
    while True:
        view = views.get(round(now, 2), view)
        seen, complete = view
        settler.update(seen, complete, seen == "", now)
        if settler.done(now):
            return now
        now = round(now + step_s, 2)


def test_waits_for_the_last_topic_and_node_name_then_settle_time() -> None:
    settler = GraphSettler(0.0)
    # two topics at 0.3 s, a third at 1.2 s (a late participant), its node named at 1.6 s
    stop = _run(settler, {0.3: ("a,b", True), 1.2: ("a,b,c", False), 1.6: ("a,b,c", True)})
    assert stop == pytest.approx(1.2 + SETTLE_S)
    assert settler.warning(stop) is None


def test_an_unnamed_endpoint_keeps_the_list_open_until_the_maximum_then_warns() -> None:
    settler = GraphSettler(0.0)
    stop = _run(settler, {0.2: ("a", False)})
    assert stop == pytest.approx(MAX_WAIT_S)
    assert settler.warning(stop) == (
        f"the graph was still changing after {MAX_WAIT_S:.1f} s of discovery (some endpoints' nodes were not "
        "named yet); the list may be incomplete: run again, or give a longer --wait")


def test_an_empty_graph_is_given_longer_before_it_counts_as_empty() -> None:
    settler = GraphSettler(0.0)
    assert _run(settler, {}) == pytest.approx(EMPTY_SETTLE_S)
    late = GraphSettler(0.0)
    assert _run(late, {2.0: ("a", True)}) == pytest.approx(2.0 + SETTLE_S)


def test_a_given_wait_is_exact_and_a_change_near_its_end_is_reported() -> None:
    settler = GraphSettler(0.0, wait_s=1.0)
    stop = _run(settler, {0.1: ("a", True), 0.8: ("a,b", True)})
    assert stop == pytest.approx(1.0)
    assert settler.warning(stop) == (
        "the graph was still changing after 1.0 s of discovery (it last changed 0.2 s before the end); the "
        "list may be incomplete: run again, or give a longer --wait")
    quiet = GraphSettler(0.0, wait_s=2.0)
    stop = _run(quiet, {0.1: ("a", True)})
    assert (stop, quiet.warning(stop)) == (pytest.approx(2.0), None)
