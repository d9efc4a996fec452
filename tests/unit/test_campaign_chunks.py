"""The campaign's chunks: every pending case once, in order, the tail smaller for the workers."""

from __future__ import annotations

from edt_tether.campaign.engine import pending_ranges
from edt_tether.campaign.spec import parse_spec
from hypothesis import given
from hypothesis import strategies as st


def _spec(cases: int, chunk_size: int):
    return parse_spec({"base": {"controller": "linear"}, "chunk_size": chunk_size,
                       "samples": {"count": cases, "seed": 1,
                                   "vary": {"initial_offset_m.0": {"uniform": [-10.0, 10.0]}}}},
                      check_cases=False)


@given(cases=st.integers(1, 400), chunk_size=st.integers(1, 60), workers=st.integers(1, 8),
       cuts=st.lists(st.integers(0, 400), max_size=6))
def test_the_chunks_cover_every_uncovered_case_once_in_order_and_none_exceeds_chunk_size(
        cases: int, chunk_size: int, workers: int, cuts: list[int]) -> None:
    bounds = sorted(min(cut, cases) for cut in cuts)
    covered = list(zip(bounds[0::2], bounds[1::2], strict=False))
    ranges = pending_ranges(_spec(cases, chunk_size), covered, workers)
    done = {case for start, stop in covered for case in range(start, stop)}
    assert [case for start, stop in ranges for case in range(start, stop)] == \
        [case for case in range(cases) if case not in done]
    assert all(0 < stop - start <= chunk_size for start, stop in ranges)


def test_full_chunks_first_then_smaller_ones_so_that_two_workers_end_together() -> None:
    sizes = [stop - start for start, stop in pending_ranges(_spec(500, 50), [], 2)]
    # full while more than 2 workers x 2 chunks of 50 remain (500 - 7 x 50 = 150 <= 200 after)
    assert sizes[:7] == [50] * 7
    # then ceil(remaining / 4): 150 -> 38, 112 -> 28, 84 -> 21, 63 -> 16, 47 -> 12 ... down to
    # chunk_size // 8 = 6; the last 7 in one, since a rest below 6 joins the chunk before it
    assert sizes[7:] == [38, 28, 21, 16, 12, 9, 7, 6, 6, 7]
    assert sum(sizes) == 500


def test_one_worker_keeps_full_chunks_longer() -> None:
    sizes = [stop - start for start, stop in pending_ranges(_spec(500, 50), [], 1)]
    assert sizes == [50] * 9 + [25, 13, 6, 6]
