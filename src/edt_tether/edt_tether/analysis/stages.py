"""The sweeps of ``edt reproduce``, run once: each stage a function of the quick flag that returns
its part of :class:`Results` (the stages' runs go through the batch engine, see
:mod:`edt_tether.analysis.maneuvers`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from edt_tether.analysis import attraction, design_study, maneuvers, sweeps
from edt_tether.analysis.maneuvers import PassThroughActuator, Run, ScenarioRunner
from edt_tether.analysis.paper_claims import PAPER_EQUILIBRIA_M
from edt_tether.analysis.progress import Progress
from edt_tether.model.equilibria import Equilibrium
from edt_tether.model.parameters import IGRF2000_G10_T, TetherParameters


@dataclass
class Results:
    """Everything the claims and figures need."""

    quick: bool
    tether: TetherParameters
    equilibria_q4: dict[float, Equilibrium]
    fig3: sweeps.Fig3Result
    family_res_q4: sweeps.EquilibriumFamily
    family_res_q3: sweeps.EquilibriumFamily
    family_mass_q4: sweeps.EquilibriumFamily
    limit_equilibria: dict[float, Equilibrium]
    """Res_u -> q4 equilibrium at large Res_u (the Res -> infinity limit)."""
    maneuvers: maneuvers.ManeuverResults
    fig5_unclamped: Run
    poles: list[sweeps.PoleTrial]
    attraction: list[sweeps.AttractionCheck]
    pole_scales: list[sweeps.PoleScaleCheck]
    fig7: dict[bool, list[sweeps.PhasePortrait]]
    gain_rows: list[maneuvers.SensitivityRow]
    trend_rows: list[maneuvers.SensitivityRow]
    field_g10_shifts: list[sweeps.VariantShift]
    emf_first_term_shifts: list[sweeps.VariantShift]
    design: design_study.DesignResults | None = None
    """Controller design beyond the paper (None: not run)."""
    maps: list[attraction.AttractionMap] = field(default_factory=list)
    """Example attraction maps: the paper's poles and the designed gain at EXAMPLE_MAP."""
    stage_times_s: dict[str, float] = field(default_factory=dict)


#: (Res_u, quadrant, extent m) of the report's two example attraction maps.
EXAMPLE_MAP = (120.0, 4, 200.0)


def example_maps(quick: bool) -> list[attraction.AttractionMap]:
    """The xy maps of the paper's poles and of the designed gain at :data:`EXAMPLE_MAP`."""
    res_u, quadrant, extent = EXAMPLE_MAP
    resolution = 11 if quick else 21
    return attraction.compute_maps([attraction.MapRequest(res_u, quadrant, gain, "xy", extent, resolution)
                                    for gain in ("poles", "designed")])


def limit_res_u_ohm(quick: bool) -> tuple[float, ...]:
    """Res_u of the large-resistance equilibria that show the Res -> infinity limit (ohm)."""
    return (1.0e3, 1.0e4) if quick else (1.0e3, 3.0e3, 1.0e4)


def run_all(quick: bool, progress: bool) -> Results:
    """Run every sweep of the report, with a progress bar per long stage on stderr."""
    runner = ScenarioRunner()
    tether = TetherParameters()
    times: dict[str, float] = {}

    def stage(name: str, total: int, work: Callable[[Callable[[], None]], object]) -> object:
        started = time.perf_counter()
        with Progress(total, name, enabled=progress) as bar:
            value = work(bar.advance)
        times[name] = time.perf_counter() - started
        return value

    def equilibria_stage(tick: Callable[[], None]) -> tuple:
        found = {}
        for res_u in PAPER_EQUILIBRIA_M:
            found[res_u] = runner.equilibrium(res_u, 4, tether)
            tick()
        res_grid, mass_grid = sweeps.family_grids(quick)
        families = []
        for quadrant in (4, 3):
            families.append(sweeps.res_u_family(res_grid, quadrant, tether, locate=runner.equilibrium))
            for member in families[-1].members:
                runner.remember(member.equilibrium, tether)
        families.append(sweeps.mass_family(mass_grid, 0.0, 4, tether, locate=runner.equilibrium))
        tick()
        limits = {}
        for res_u in limit_res_u_ohm(quick):
            limits[res_u] = runner.equilibrium(res_u, 4, tether)
            tick()
        fig3 = sweeps.fig3()
        tick()
        g10 = sweeps.variant_shifts(
            list(found.values()), tether.with_changes(field_surface_tesla=abs(IGRF2000_G10_T))
        )
        first = sweeps.variant_shifts(list(found.values()), TetherParameters(include_quadratic_emf=False))
        tick()
        return found, families, limits, fig3, g10, first

    found, families, limits, fig3, g10, first = stage(
        "equilibria and families", len(PAPER_EQUILIBRIA_M) + len(limit_res_u_ohm(quick)) + 3, equilibria_stage
    )

    def maneuver_stage(tick: Callable[[], None]) -> tuple:
        paper = maneuvers.run_paper_maneuvers(runner, quick, tick)
        free = runner.run(
            "Fig. 5, Res_u < 0 allowed", maneuvers.fig5_scenario(), actuator=PassThroughActuator()
        )
        tick()
        return paper, free

    paper_runs, fig5_free = stage("paper maneuvers", maneuvers.paper_maneuver_run_count(quick) + 1,
                                  maneuver_stage)
    poles = stage(
        "Fig. 5 pole search",
        len(sweeps.pole_search_sets(quick)),
        lambda tick: sweeps.pole_search(runner, quick, tick),
    )
    attraction = stage(
        "linear-law attraction",
        sweeps.attraction_run_bound(quick),
        lambda tick: sweeps.attraction_checks(runner, quick, tick),
    )
    scales = stage(
        "pole distance vs attraction",
        sweeps.pole_scale_run_bound(quick),
        lambda tick: sweeps.pole_scale_checks(runner, quick, tick),
    )
    fig7 = stage(
        "Fig. 7 phase portraits", sweeps.fig7_run_count(quick), lambda tick: sweeps.fig7(runner, quick, tick)
    )
    gain_rows, trend_rows = stage(
        "FL gain/reference sensitivity",
        maneuvers.sensitivity_run_count(quick),
        lambda tick: maneuvers.fl_sensitivity(runner, quick, tick),
    )
    design = design_study.run_design_study(runner, quick, stage)
    maps = stage("example attraction maps", 1, lambda tick: example_maps(quick))
    return Results(
        quick,
        tether,
        found,
        fig3,
        *families,
        limits,
        paper_runs,
        fig5_free,
        poles,
        attraction,
        scales,
        fig7,
        gain_rows,
        trend_rows,
        g10,
        first,
        design,
        maps,
        times,
    )
