"""Controller design beyond the paper, for ``edt reproduce``: the designed gain's search, the
domain of the linear law along the Res_u family, scheduled vs feedback-linearization
maneuvers, and the current each maneuver needs.

Every run goes through the batch engine. Each result is a row of the report's "Beyond the
paper" table with the command that reproduces it (:func:`design_rows`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from edt_tether.analysis.claims import DIFFERS, NOT_REPRODUCED, REPRODUCED, Claim
from edt_tether.analysis.maneuvers import (
    FL_FIGURES,
    Run,
    RunRequest,
    ScenarioRunner,
    fig5_scenario,
    fl_scenario,
)
from edt_tether.control import design, domain
from edt_tether.control.linear import linear_law
from edt_tether.control.scheduled import PROBE_DIRECTIONS, PROBE_RADII_M, probe_scenarios, verified_radius_m
from edt_tether.model.errors import ParameterError
from edt_tether.scenario import Scenario

Tick = Callable[[], None]

#: The (degree of stability, control weight) candidates of the designed gain's search.
SEARCH_DEGREES = (0.1, 0.2, 0.4, 0.8)
SEARCH_WEIGHTS = (0.01, 1.0, 100.0)
#: Equilibria the search scores its candidates on (ohm; both quadrants).
SEARCH_RES_U_OHM = (10.0, 120.0, 300.0)
#: Equilibria of the family view (ohm; both quadrants, both gains).
FAMILY_RES_U_OHM = (0.0, 10.0, 30.0, 50.0, 90.0, 120.0, 200.0, 300.0)
#: "Tens of metres": the designed gain must settle from at least this far at Res_u >= 120 ohm.
NEAR_VERTICAL_RES_U_OHM = 120.0
TENS_OF_METRES_M = 10.0
#: Current limits of the "which maneuvers become impossible" table (A).
CURRENT_LIMITS_A = (6.0, 5.0, 4.0, 3.0)


def _search_candidates(quick: bool) -> list[tuple[float, float]]:
    degrees = (0.1, 0.4) if quick else SEARCH_DEGREES
    weights = (1.0, 100.0) if quick else SEARCH_WEIGHTS
    return [(a, rho) for a in degrees for rho in weights]


def _search_res_u(quick: bool) -> tuple[float, ...]:
    return (10.0, 120.0) if quick else SEARCH_RES_U_OHM


def family_res_u(quick: bool) -> tuple[float, ...]:
    return (0.0, 10.0, 50.0, 120.0, 300.0) if quick else FAMILY_RES_U_OHM


@dataclass(frozen=True)
class SearchRow:
    """One candidate of the designed gain's search: its verified radius at each equilibrium."""

    degree_of_stability: float
    control_weight: float
    radii_m: dict[tuple[float, int], float]

    @property
    def score(self) -> float:
        """Sum over the equilibria of log10(1 + radius / 1 m): every equilibrium counts, none dominates."""
        return float(sum(math.log10(1.0 + r) for r in self.radii_m.values()))

    @property
    def chosen(self) -> bool:
        return (self.degree_of_stability, self.control_weight) == (design.DEGREE_OF_STABILITY,
                                                                    design.CONTROL_WEIGHT)


def _hold(res_u_ohm: float, quadrant: int, gain: str) -> Scenario:
    return Scenario(controller="linear", from_res_u_ohm=res_u_ohm, to_res_u_ohm=res_u_ohm, quadrant=quadrant,
                    linear_gain=gain)


#: Probe rings of each round of :func:`_probe_radii` (ring indices into PROBE_RADII_M, from, to):
#: one ring a round, the centre probe with the first. Measured on the full report's 104 sets:
#: 14.9 M kernel steps, against 16.5 M in three rounds and 20.0 M for every probe.
RING_ROUNDS = tuple((ring, ring + 1) for ring in range(len(PROBE_RADII_M)))


def _ring_probes(first_ring: int, last_ring: int) -> range:
    """Positions, in :func:`probe_scenarios`' order, of the probes of rings [first, last)."""
    return range(1 + first_ring * PROBE_DIRECTIONS if first_ring else 0, 1 + last_ring * PROBE_DIRECTIONS)


def _probe_radii(cases: Sequence[Sequence], known: dict[bytes, np.ndarray] | None = None) -> list[float]:
    """The verified radius of every probe set (each a list of prepared cases, in the order of
    :func:`probe_scenarios`), ring by ring on the batch engine.

    The radius is the largest ring out to which every probe settled, so once a ring has an
    unsettled probe the larger rings cannot change it: they run in later rounds
    (:data:`RING_ROUNDS`) for the sets that are still whole only, and count as unsettled
    otherwise. ``known`` (kernel input bytes -> outcome row, filled here) runs a case whose
    kernel inputs another case already had only once: equal inputs, equal outcome. Both give
    the radii of running every probe (test_design_probes).
    """
    from edt_tether import batch

    known = {} if known is None else known
    settled = [[False] * len(cases_of_set) for cases_of_set in cases]
    whole = list(range(len(cases)))
    for first_ring, last_ring in RING_ROUNDS:
        positions = [(s, p) for s in whole for p in _ring_probes(first_ring, last_ring)]
        keys = batch.kernel_input_bytes([cases[s][p] for s, p in positions])
        missing = {key: cases[s][p] for key, (s, p) in zip(keys, positions, strict=True) if key not in known}
        known.update(zip(missing, batch.run(list(missing.values())), strict=True))
        for key, (s, p) in zip(keys, positions, strict=True):
            settled[s][p] = domain.verdict(batch.summary(cases[s][p], known[key])).settled
        whole = [s for s in whole if all(settled[s][:1 + last_ring * PROBE_DIRECTIONS])]
    return [verified_radius_m(flags) for flags in settled]


def gain_search(quick: bool, tick: Tick | None = None,
                known: dict[bytes, np.ndarray] | None = None) -> list[SearchRow]:
    """Every candidate (a, rho) of :func:`edt_tether.control.design.lqr_gain`, scored on
    attraction probes (:mod:`edt_tether.control.scheduled`'s rings) about each search equilibrium
    (``known``: outcomes of earlier probes, see :func:`_probe_radii`)."""
    from edt_tether import batch

    keys = [(r, q) for r in _search_res_u(quick) for q in (3, 4)]
    # The probes of an equilibrium, prepared once; each candidate replaces their law.
    probes = {(res_u, quadrant): [batch.prepare(s) for s in probe_scenarios(_hold(res_u, quadrant, "poles"),
                                                                           res_u, res_u)]
              for res_u, quadrant in keys}
    sets, labels = [], []
    for degree, weight in _search_candidates(quick):
        for res_u, quadrant in keys:
            cases = probes[(res_u, quadrant)]
            gain = design.lqr_gain(cases[0].target, degree, weight)
            law = linear_law(cases[0].target, gain)
            sets.append([case._replace(law=law) for case in cases])
            labels.append((degree, weight, res_u, quadrant))
    radii = _probe_radii(sets, known)
    rows: dict[tuple[float, float], dict[tuple[float, int], float]] = {}
    for (degree, weight, res_u, quadrant), radius in zip(labels, radii, strict=True):
        rows.setdefault((degree, weight), {})[(res_u, quadrant)] = radius
        if tick is not None:
            tick()
    return [SearchRow(d, w, r) for (d, w), r in rows.items()]


@dataclass(frozen=True)
class FamilyDomain:
    """Verified radius of the linear law about one family member, for one gain."""

    res_u_ohm: float
    quadrant: int
    gain: str
    radius_m: float


def family_domains(quick: bool, tick: Tick | None = None,
                   known: dict[bytes, np.ndarray] | None = None) -> list[FamilyDomain]:
    """The linear law's verified radius along the Res_u family, both quadrants, both gains
    (``known``: outcomes of earlier probes, e.g. the search's, see :func:`_probe_radii`)."""
    from edt_tether import batch

    keys = [(r, q, g) for g in ("poles", "designed") for q in (3, 4) for r in family_res_u(quick)]
    sets = [[batch.prepare(s) for s in probe_scenarios(_hold(r, q, g), r, r)] for r, q, g in keys]
    radii = _probe_radii(sets, known)
    if tick is not None:
        for _ in keys:
            tick()
    return [FamilyDomain(r, q, g, radius) for (r, q, g), radius in zip(keys, radii, strict=True)]


def family_run_count(quick: bool) -> int:
    return 4 * len(family_res_u(quick))


def search_run_count(quick: bool) -> int:
    return len(_search_candidates(quick)) * 2 * len(_search_res_u(quick))


# --- Maneuvers: designed Fig. 5, scheduled vs FL, current needs -------------------------------

#: Maneuvers of the scheduled-vs-FL comparison beyond Figs. 8-10: (label, from, to, quadrant).
OTHER_PAIRS = (("10 -> 120 ohm, q3", 10.0, 120.0, 3), ("50 -> 10 ohm, q4", 50.0, 10.0, 4),
               ("120 -> 300 ohm, q3", 120.0, 300.0, 3))
#: Simulated time of a scheduled maneuver (s): it has no prescribed duration.
SCHEDULED_DURATION_S = 100000.0
#: A maneuver has arrived when |x_A - x_A*| stays within this for the rest of the run (m).
ARRIVAL_TOLERANCE_M = 1.0


@dataclass(frozen=True)
class ManeuverFigures:
    """The numbers of one maneuver that the comparison table shows."""

    arrival_time_s: float
    """First time after which |x_A - x_A*| <= ARRIVAL_TOLERANCE_M for the rest of the run (NaN: never)."""
    y_peak_to_peak_after_arrival_m: float
    res_total_min_ohm: float
    current_max_abs_a: float


def maneuver_figures(run: Run) -> ManeuverFigures:
    """Arrival time, y_A peak-to-peak after it, smallest applied Res, largest |I| of a run."""
    states = run.states
    summary = run.result.summary()
    target = run.result.setup.target
    if not run.metrics.ok or not len(states):
        return ManeuverFigures(math.nan, math.nan, run.metrics.res_total_min_ohm,
                               summary["current_max_abs_a"] or math.nan)
    outside = np.nonzero(np.abs(states[:, 0] - target.x_m) > ARRIVAL_TOLERANCE_M)[0]
    first = 0 if not len(outside) else int(outside[-1]) + 1
    if first >= len(states):
        return ManeuverFigures(math.nan, math.nan, summary["res_total_min_ohm"], summary["current_max_abs_a"])
    ys = states[first:, 2]
    return ManeuverFigures(float(run.time_s[first]), float(np.ptp(ys)), summary["res_total_min_ohm"],
                           summary["current_max_abs_a"])


@dataclass
class Comparison:
    """One maneuver by feedback linearization and by the scheduled law (designed gains)."""

    label: str
    feedback: Run
    scheduled: Run | None
    """None: no schedule (the reason is in ``schedule_error``)."""
    stages: tuple
    schedule_error: str | None


@dataclass
class DesignResults:
    """Everything of the design study."""

    search: list[SearchRow]
    family: list[FamilyDomain]
    fig5_designed: list[Run]
    """The Fig. 5 maneuver with the designed gain, quadrants 4 and 3."""
    comparisons: list[Comparison]
    current_runs: dict[str, Run]
    """Unlimited runs of the paper's maneuvers (peak current needs)."""
    limited_runs: dict[tuple[str, float], Run]
    """The same with each current limit of CURRENT_LIMITS_A."""


def _comparison_pairs(quick: bool) -> list[tuple[str, Scenario]]:
    pairs = [(f"Fig. {key.removeprefix('fig')}: {m['from_res_u_ohm']:g} -> {m['to_res_u_ohm']:g} ohm, "
              f"q{m['quadrant']}, {m['maneuver_time_s']:g} s", fl_scenario(m))
             for key, m in FL_FIGURES.items()]
    others = OTHER_PAIRS[:1] if quick else OTHER_PAIRS
    pairs += [(label, fl_scenario(dict(from_res_u_ohm=a, to_res_u_ohm=b, quadrant=q,
                                       maneuver_time_s=30000.0))) for label, a, b, q in others]
    return pairs


def current_maneuvers() -> dict[str, Scenario]:
    """The paper's maneuvers (Figs. 8-10 by FL, Fig. 8 hybrid) and Fig. 5 with the designed gain."""
    runs = {f"Fig. {key.removeprefix('fig')} (FL)": fl_scenario(m) for key, m in FL_FIGURES.items()}
    runs["Fig. 8 (hybrid)"] = fl_scenario(FL_FIGURES["fig8"], controller="hybrid")
    runs["Fig. 5 q4 (linear, designed gain)"] = fig5_scenario(linear_gain="designed")
    return runs


def run_design_maneuvers(runner: ScenarioRunner, quick: bool, tick: Tick | None = None) -> tuple:
    """Fig. 5 with the designed gain, scheduled vs FL, and the current-limit runs, in one batch."""
    from edt_tether.scenario import build

    requests = [RunRequest(f"Fig. 5 designed gain, q{q}", fig5_scenario(quadrant=q, linear_gain="designed"))
                for q in (4, 3)]
    pairs = _comparison_pairs(quick)
    schedules: list[tuple[tuple, str | None]] = []
    for label, feedback in pairs:
        requests.append(RunRequest(f"{label}, FL", feedback))
        scheduled = replace(feedback, controller="scheduled", linear_gain="designed",
                            duration_s=SCHEDULED_DURATION_S)
        try:
            stages = build(scheduled).controller.stages
            schedules.append((stages, None))
            requests.append(RunRequest(f"{label}, scheduled", scheduled))
        except ParameterError as error:
            schedules.append(((), str(error)))
    maneuvers = current_maneuvers()
    requests += [RunRequest(label, scenario) for label, scenario in maneuvers.items()]
    limited_keys = [(label, limit) for label in maneuvers for limit in CURRENT_LIMITS_A]
    requests += [RunRequest(f"{label}, |I| <= {limit:g} A", replace(
        maneuvers[label], tether=maneuvers[label].tether.with_changes(max_current_a=limit)))
        for label, limit in limited_keys]
    runs = iter(runner.run_many(requests))
    fig5 = [next(runs), next(runs)]
    comparisons = []
    for (label, _), (stages, error) in zip(pairs, schedules, strict=True):
        feedback = next(runs)
        scheduled = next(runs) if error is None else None
        comparisons.append(Comparison(label, feedback, scheduled, stages, error))
    current = {label: next(runs) for label in maneuvers}
    limited = {key: next(runs) for key in limited_keys}
    if tick is not None:
        tick()
    return fig5, comparisons, current, limited


def run_design_study(runner: ScenarioRunner, quick: bool, stage: Callable) -> DesignResults:
    """The design study's stages under the report's progress bars (``stage(name, total, work)``)."""
    # The search's probes of the chosen (a, rho) are the family's designed-gain probes there.
    known: dict[bytes, np.ndarray] = {}
    search = stage("designed-gain search", search_run_count(quick),
                   lambda tick: gain_search(quick, tick, known))
    family = stage("domains along the family", family_run_count(quick),
                   lambda tick: family_domains(quick, tick, known))
    fig5, comparisons, current, limited = stage(
        "design maneuvers", 1, lambda tick: run_design_maneuvers(runner, quick, tick))
    return DesignResults(search, family, fig5, comparisons, current, limited)


# --- Rows of the report --------------------------------------------------------------------------

def _radius(results: DesignResults, res_u: float, quadrant: int, gain: str) -> float:
    return next(f.radius_m for f in results.family
                if f.res_u_ohm == res_u and f.quadrant == quadrant and f.gain == gain)


def _arrived(run: Run) -> bool:
    return bool(run.metrics.converged or run.metrics.settled)


def current_verdict(peaks: dict[str, float], arrived: dict[tuple[str, float], bool]) -> tuple[str, str]:
    """(verdict, difference) of the current-limit claim: reproduced if every maneuver whose peak
    stays under a limit still arrives and every one that needs more does not; differs if some
    that need more still arrive (the law saturates and recovers)."""
    below_fail = [key for key, done in arrived.items() if peaks[key[0]] <= key[1] and not done]
    above_arrive = [key for key, done in arrived.items() if peaks[key[0]] > key[1] and done]
    if below_fail:
        label, limit = below_fail[0]
        return NOT_REPRODUCED, f"{label} fails under {limit:g} A although it needs less"
    if above_arrive:
        return DIFFERS, "still arrive above their peak need: " + ", ".join(
            f"{label} at {limit:g} A" for label, limit in above_arrive)
    return REPRODUCED, "none"


def design_claims(results: DesignResults, res_i_ohm: float) -> list[tuple[Claim, str]]:
    """The "Beyond the paper" rows, each with the command that reproduces it."""
    rows: list[tuple[Claim, str]] = []
    fig5 = results.fig5_designed
    works = all(run.metrics.settled and run.metrics.res_u_feasible for run in fig5)
    lowest = min(r.metrics.res_total_commanded_min_ohm for r in fig5)
    rows.append((Claim(
        "designed_gain_fig5", "Sec. IV ('a proper choice of gains')",
        "the linear law takes A from the 10 ohm to the 50 ohm equilibrium with Res > Res_i",
        "; ".join(f"{run.label}: {'settles' if run.metrics.settled else 'fails'}, final error "
                  f"{run.metrics.final_error_m:.1e} m, min commanded Res "
                  f"{run.metrics.res_total_commanded_min_ohm:.1f} ohm" for run in fig5),
        f"min Res - Res_i = {lowest - res_i_ohm:+.1f} ohm", REPRODUCED if works else NOT_REPRODUCED,
        "" if works else "the designed gain does not make the Fig. 5 maneuver work"),
        "edt simulate --controller linear --linear-gain designed --from-res-u 10 --to-res-u 50 "
        "--quadrant 4 --duration 60000 (and --quadrant 3)"))
    vertical = sorted({f.res_u_ohm for f in results.family if f.res_u_ohm >= NEAR_VERTICAL_RES_U_OHM})
    designed = {(r, q): _radius(results, r, q, "designed") for r in vertical for q in (3, 4)}
    poles = {(r, q): _radius(results, r, q, "poles") for r in vertical for q in (3, 4)}
    ok = all(v >= TENS_OF_METRES_M for v in designed.values())
    rows.append((Claim(
        "designed_gain_near_vertical", "Sec. IV",
        "a proper choice of gains stabilizes near-vertical equilibria (Res_u >= 120 ohm) from tens of metres",
        "verified radius, designed (paper's poles): " + ", ".join(
            f"{r:g} ohm q{q} {designed[(r, q)]:g} m ({poles[(r, q)]:g} m)" for r, q in designed),
        f"smallest designed radius {min(designed.values()):g} m", REPRODUCED if ok else NOT_REPRODUCED,
        "" if ok else f"below {TENS_OF_METRES_M:g} m somewhere"),
        "edt attraction --res-u 120 --quadrant 4 --linear-gain designed --extent 200 --out DIR"))
    comparisons = results.comparisons
    done = [c for c in comparisons if c.scheduled is not None and c.scheduled.metrics.settled]
    every = len(done) == len(comparisons)
    rows.append((Claim(
        "gain_scheduling_maneuvers", "Sec. IV, last sentence",
        "gain scheduling along the equilibrium family performs equilibrium-to-equilibrium maneuvers",
        "; ".join(f"{c.label}: " + (f"{len(c.stages)} stages, settles" if c in done
                                    else (c.schedule_error or "does not settle")) for c in comparisons),
        f"{len(done)} of {len(comparisons)} maneuvers", REPRODUCED if every else NOT_REPRODUCED,
        "" if every else "see the scheduled-vs-FL table"),
        "edt simulate --controller scheduled --linear-gain designed --from-res-u 10 --to-res-u 300 "
        "--quadrant 4 --duration 100000"))
    peaks = {label: run.result.summary()["current_max_abs_a"] for label, run in results.current_runs.items()}
    arrived = {key: _arrived(run) for key, run in results.limited_runs.items()}
    verdict, difference = current_verdict(peaks, arrived)
    failing = {limit: [label for label in peaks if not arrived[(label, limit)]] for limit in CURRENT_LIMITS_A}
    rows.append((Claim(
        "current_limit_maneuvers", "Conclusions",
        "only maneuvers whose current stays below the plasma contactor's limit are possible",
        "peak |I|: " + ", ".join(f"{label} {peak:.2f} A" for label, peak in peaks.items()) + ". Impossible: "
        + "; ".join(f"under {limit:g} A " + (", ".join(labels) if labels else "none")
                    for limit, labels in failing.items()),
        difference, verdict, "" if verdict == REPRODUCED else "see the current table"),
        "edt simulate --max-current 4 (Fig. 8; the others with their flags, e.g. --controller hybrid)"))
    return rows
