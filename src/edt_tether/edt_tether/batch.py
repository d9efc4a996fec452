"""Batch kernel: many closed-loop runs per call, from the same kernels compiled by numba.

A case is a :class:`~edt_tether.scenario.Scenario`. :func:`prepare` builds its objects exactly
as ``edt simulate`` does (:func:`edt_tether.scenario.build`: equilibria, gains, reference,
actuator) and takes their kernel settings; :func:`run` packs a list of prepared cases into
float tables and runs :func:`edt_tether.model.kernels.run_table` on them, compiled
(:func:`compiled_kernels`), or interpreted for a check; :func:`summary` turns a case's
outcome into the keys of ``edt simulate --json`` with the sentences of :mod:`edt_tether.loop`.

Decision, measured (docs/batch.md): the kernels are one source, run interpreted by the scalar
path (``simulate()``, the ROS nodes) and compiled here, so ``edt simulate`` and a node start
without importing numba (0.9 s here) or compiling, while a campaign runs the same arithmetic
50-100x faster. A case's outcome equals ``edt simulate`` of its scenario
(tests/integration/test_batch.py).
"""

from __future__ import annotations

import contextlib
import functools
import math
import time
import types
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any, NamedTuple

import numpy as np

from edt_tether.loop import (
    Failure,
    controller_failure,
    diverged_sentence,
    divergence_limit_m,
    law_output_failure,
    plant_failure,
    summary_from_totals,
    window_start_s,
)
from edt_tether.model import kernels
from edt_tether.model.dynamics import model_error
from edt_tether.model.equilibria import Equilibrium, equilibrium_in_quadrant
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import TetherParameters
from edt_tether.scenario import Scenario, ScenarioSetup, build


@functools.cache
def compiled_kernels() -> types.SimpleNamespace:
    """Every function of :mod:`edt_tether.model.kernels`, compiled by numba (cached on disk).

    Each function is cloned with a namespace in which the other kernels are their compiled
    versions, so that a compiled kernel calls compiled kernels; the interpreted module stays
    as it is for the scalar path in the same process. All kernels live in one file, whose
    change invalidates numba's cache of every one of them.

    ``inline="always"`` (numba IR inlining, no fast-math: the arithmetic and its bits stay
    the interpreted kernels', tests/integration/test_batch.py): a Fig.-8-length case took 5.8
    (linear) and 8.8 ms (FL) as calls, 3.3 and 6.0 ms inlined (2.3-2.6 and 4.8-5.1 ms since
    RK4's stages pass the root's sine and cosine on, kernels.warm_concave_root). The price is the first
    compile, once per kernel change and host (numba's cache keeps it): 52 s for the one entry
    point of :func:`run` and :func:`run_recorded` (122 s when each had its own, since inlining
    copies the whole closed loop into each). RK4's four stages from one call site in a loop
    would compile in 35 s but ran 5-13 % slower compiled (same-process A/B), so they stay
    written out. A change of these options needs the cache (``model/__pycache__/*.nbi,
    *.nbc``) removed.
    """
    import numba

    namespace: dict[str, Any] = dict(vars(kernels))
    functions = [name for name, value in vars(kernels).items()
                 if isinstance(value, types.FunctionType) and value.__module__ == kernels.__name__]
    for name in functions:
        function = getattr(kernels, name)
        clone = types.FunctionType(function.__code__, namespace, name, function.__defaults__,
                                   function.__closure__)
        clone.__qualname__ = function.__qualname__
        clone.__doc__ = function.__doc__
        namespace[name] = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(clone)
    return types.SimpleNamespace(**{name: namespace[name] for name in functions})


@contextlib.contextmanager
def _compile_lock() -> Iterator[None]:
    """An exclusive lock of this host's processes that compile the kernels of this file.

    Processes started together (a campaign's workers on a fresh host, ``make test``'s two
    workers if its warm-up did not run first) would each compile the same entry point at once,
    for the same cache; under the lock one compiles and the others then load its cache. Without a
    writable temporary directory there is no lock (each process may compile).
    """
    import fcntl
    import hashlib
    import tempfile
    from pathlib import Path

    digest = hashlib.sha256(str(Path(kernels.__file__).resolve()).encode()).hexdigest()[:16]
    try:
        handle = open(Path(tempfile.gettempdir()) / f"edt_tether-numba-{digest}.lock", "a")  # noqa: SIM115
    except OSError:
        yield
        return
    with handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield


@functools.cache
def compiled_run_table() -> Callable[..., None]:
    """The compiled :func:`edt_tether.model.kernels.run_table`, compiled or loaded from numba's
    cache and its machine code loaded (numba does both at the first call, not at
    :func:`compiled_kernels`), under :func:`_compile_lock`."""
    run_table = compiled_kernels().run_table
    table = np.empty((0, 1))
    with _compile_lock():
        run_table(table, table, table, table, table, np.empty((0, kernels.OUTCOME_COLUMNS)),
                  np.empty((0, 0, kernels.SAMPLE_COLUMNS)))
    return run_table


@functools.cache
def compiled_polish() -> Callable[..., tuple[float, float, float, float, int]]:
    """The compiled :func:`edt_tether.model.kernels.polish_rest_point` (the second entry point:
    the equilibria of :func:`prepare`), compiled (17 s here) or loaded under :func:`_compile_lock`,
    so that a campaign's workers on a fresh host do not each compile it at their first case."""
    from edt_tether.model.dynamics import model_constants

    polish = compiled_kernels().polish_rest_point
    with _compile_lock():
        polish(model_constants(TetherParameters()), 50.0, 1000.0, -3000.0, 0)
    return polish


class PreparedCase(NamedTuple):
    """A case's kernel inputs, and what its summary needs besides the outcome."""

    constants: kernels.ModelConstants
    law: kernels.LawSettings
    law_state: kernels.LawState
    potentiometer: kernels.PotentiometerSettings
    plan: kernels.CasePlan
    scenario: Scenario
    target: Equilibrium


@functools.lru_cache(maxsize=4096)
def _equilibrium(res_u_ohm: float, quadrant: int, tether: TetherParameters) -> Equilibrium:
    """:func:`equilibrium_in_quadrant` with the compiled polish (cached)."""
    return equilibrium_in_quadrant(res_u_ohm, quadrant, tether, compiled_polish())


def _build(scenario: Scenario) -> ScenarioSetup:
    """:func:`edt_tether.scenario.build`, with the equilibria of repeated parameters cached."""
    return build(scenario, equilibrium=_equilibrium)


def prepare(scenario: Scenario) -> PreparedCase:
    """The kernel inputs of ``scenario``, from the objects ``edt simulate`` would build.

    Raises
    ------
    ParameterError
        If the scenario has no start or target equilibrium (as ``edt simulate`` does).
    """
    return prepare_setup(_build(scenario))


def prepare_setup(setup: ScenarioSetup,
                  potentiometer: kernels.PotentiometerSettings | None = None) -> PreparedCase:
    """The kernel inputs of a built setup; ``potentiometer`` replaces its actuator's settings."""
    scenario = setup.scenario
    controller = setup.controller
    law = controller.law
    law_state = getattr(controller, "state", None)
    if law_state is None:
        nonlinear = getattr(controller, "nonlinear", None)
        law_state = (nonlinear.state if nonlinear is not None
                     else kernels.LawState(0.0, math.pi, math.nan, 0))
    actuator = setup.actuator
    start = setup.initial_state
    target = setup.target
    plan = kernels.CasePlan(
        start[0], start[1], start[2], start[3],
        actuator.wiper_ohm if potentiometer is None else setup.start.res_u_ohm, scenario.step_count,
        scenario.control_period_s, scenario.substep_s, target.x_m, target.y_m,
        divergence_limit_m(start, target.x_m, target.y_m, scenario.divergence_error_m),
        window_start_s(scenario.controller, scenario.maneuver_time_s))
    settings = actuator.config.settings() if potentiometer is None else potentiometer
    return PreparedCase(setup.model.constants, law, law_state, settings, plan, scenario, target)


def flat_fields(values: tuple) -> list[float]:
    """The numbers of a NamedTuple in field order, nested tuples (a law's stages) flattened."""
    flat: list[float] = []
    for value in values:
        if isinstance(value, tuple):
            flat += flat_fields(value)
        else:
            flat.append(float(value))
    return flat


def _table(rows: Sequence[tuple]) -> np.ndarray:
    """NamedTuples of numbers (bools, ints, floats) as a 2-D float array, fields in order.

    Cases share settings objects (a model's constants, one law for a probe set), so each
    distinct object is flattened once (by identity: every row stays alive during the call)."""
    flattened: dict[int, list[float]] = {}
    table = []
    for row in rows:
        flat = flattened.get(id(row))
        if flat is None:
            flat = flattened[id(row)] = flat_fields(row)
        table.append(flat)
    return np.array(table, dtype=float).reshape(len(rows), -1)


#: Threads :func:`run` and :func:`run_recorded` split a batch over (see :func:`kernel_threads`).
_THREADS = 1
#: A threaded batch is cut into about this many chunks per thread, so that a thread that drew
#: the long cases does not leave the other idle.
_CHUNKS_PER_THREAD = 4


@contextlib.contextmanager
def kernel_threads(count: int) -> Iterator[None]:
    """Run the compiled kernels of :func:`run` and :func:`run_recorded` on ``count`` threads
    inside the block (default outside: 1, the caller's thread).

    The compiled kernels release the GIL (``nogil``) and every case is independent, so a case's
    outcome and samples are the same bits whatever the thread count or chunking (test:
    tests/integration/test_batch_threads.py). A campaign worker keeps 1: its parallelism is the
    worker processes.
    """
    global _THREADS
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ParameterError(f"kernel threads = {count!r} must be an integer >= 1")
    previous, _THREADS = _THREADS, count
    try:
        yield
    finally:
        _THREADS = previous


def _spread(run_table: Callable[..., None], arrays: Sequence[np.ndarray]) -> None:
    """``run_table(*arrays)`` over consecutive row slices of every array (the input tables, then
    the outputs, all with one row per case), on the kernel threads."""
    count = len(arrays[0])
    threads = min(_THREADS, count)
    if threads <= 1:
        run_table(*arrays)
        return
    chunk = -(-count // (threads * _CHUNKS_PER_THREAD))
    with ThreadPoolExecutor(threads) as pool:
        futures = [pool.submit(run_table, *(array[start:start + chunk] for array in arrays))
                   for start in range(0, count, chunk)]
        for future in futures:
            future.result()


#: The fields of a PreparedCase the kernels read, in the order of run_table's arguments.
_KERNEL_INPUTS = ("constants", "law", "law_state", "potentiometer", "plan")


def _case_tables(cases: Sequence[PreparedCase]) -> list[np.ndarray]:
    return [_table([getattr(case, name) for case in cases]) for name in _KERNEL_INPUTS]


def kernel_input_bytes(cases: Sequence[PreparedCase]) -> list[bytes]:
    """Everything the kernels read of each case, as bytes: two cases with the same bytes have the
    same outcome row and samples (the kernels are deterministic functions of their inputs)."""
    tables = _case_tables(cases)
    return [b"".join(table[index].tobytes() for table in tables) for index in range(len(cases))]


def run(cases: Sequence[PreparedCase], compiled: bool = True) -> np.ndarray:
    """Every case's outcome row (:data:`edt_tether.model.kernels.OUTCOME_COLUMNS` floats)."""
    out = np.empty((len(cases), kernels.OUTCOME_COLUMNS))
    if not cases:
        return out
    run_table = compiled_run_table() if compiled else kernels.run_table
    _spread(run_table, [*_case_tables(cases), out, np.empty((len(cases), 0, kernels.SAMPLE_COLUMNS))])
    return out


def outcome(row: np.ndarray) -> kernels.CaseOutcome:
    """A case's outcome row (:func:`edt_tether.model.kernels.run_table`) as its NamedTuple."""
    counts = (0, 4, 5, 7)
    totals = kernels.RunTotals(*(int(row[k]) if k in counts else float(row[k]) for k in range(15)))
    return kernels.CaseOutcome(totals, int(row[15]), float(row[16]), int(row[17]), float(row[18]),
                               float(row[19]), float(row[20]), int(row[21]), int(row[22]), int(row[23]),
                               float(row[24]))


def run_recorded(cases: Sequence[PreparedCase],
                 compiled: bool = True) -> tuple[np.ndarray, list[np.ndarray]]:
    """Every case's outcome row and its samples (rows of ``kernels.SAMPLE_COLUMNS``, one per
    control instant), from :func:`edt_tether.model.kernels.run_table`.

    Cases are run in groups of equal step count, so a long run does not size every case's buffer.
    """
    out = np.empty((len(cases), kernels.OUTCOME_COLUMNS))
    samples: list[np.ndarray] = [np.empty((0, kernels.SAMPLE_COLUMNS))] * len(cases)
    run_table = compiled_run_table() if compiled else kernels.run_table
    groups: dict[int, list[int]] = {}
    for index, case in enumerate(cases):
        groups.setdefault(case.plan.steps, []).append(index)
    for steps, indices in groups.items():
        rows = np.empty((len(indices), kernels.OUTCOME_COLUMNS))
        buffer = np.full((len(indices), steps + 1, kernels.SAMPLE_COLUMNS), math.nan)
        _spread(run_table, [*_case_tables([cases[i] for i in indices]), rows, buffer])
        for position, index in enumerate(indices):
            out[index] = rows[position]
            samples[index] = buffer[position, :int(rows[position, 0])].copy()
    return out, samples


def warm_compiled() -> float:
    """:func:`compiled_run_table` (the kernels' entry point of :func:`run` and
    :func:`run_recorded`) and :func:`compiled_polish` (of :func:`prepare`'s equilibria); returns
    the seconds it took.

    A campaign worker runs it at its warm-up. (``make test`` compiles only
    :func:`compiled_run_table` beside its realtime tests: the Makefile says why.)
    """
    started = time.perf_counter()
    compiled_run_table()
    compiled_polish()
    return time.perf_counter() - started


def failure_sentence(case: PreparedCase, ended: kernels.CaseOutcome) -> str | None:
    """The ``failure`` sentence ``simulate()`` gives the same event (:mod:`edt_tether.loop`)."""
    failure = Failure(ended.failure)
    if failure == Failure.NONE:
        return None
    if failure == Failure.DIVERGED:
        return diverged_sentence(case.plan.divergence_limit_m, ended.failure_time_s)
    if ended.status == kernels.NON_FINITE_COMMAND:
        return law_output_failure(ended.failure_time_s, ended.failure_detail)
    error = model_error(case.scenario.tether, ended.status, ended.failure_x_m, ended.failure_y_m,
                        ended.failure_detail, ended.failure_detail)
    if failure == Failure.CONTROLLER:
        return controller_failure(ended.failure_time_s, error)
    return plant_failure(ended.failure_time_s, error)


def summary(case: PreparedCase, row: np.ndarray, wall_time_s: float = math.nan) -> dict[str, Any]:
    """The keys of ``edt simulate --json`` for a case's outcome row."""
    ended = outcome(row)
    scenario = case.scenario
    switch = ended.switch_time_s
    return summary_from_totals(
        ended.totals, failure=failure_sentence(case, ended), controller=scenario.controller,
        target_x_m=case.target.x_m, target_y_m=case.target.y_m,
        x_tolerance_m=scenario.convergence_x_tolerance_m, y_bound_m=scenario.convergence_y_bound_m,
        infeasible_command_count=ended.infeasible_count,
        hybrid_switch_time_s=None if math.isnan(switch) else switch, wall_time_s=wall_time_s)


def simulate_many(scenarios: Sequence[Scenario], compiled: bool = True) -> list[dict[str, Any]]:
    """The summary of every scenario, or ``{"ok": False, "failure": reason}`` for one that has
    no equilibrium; never raises for one case."""
    prepared: list[PreparedCase | None] = []
    errors: list[str | None] = []
    for scenario in scenarios:
        try:
            prepared.append(prepare(scenario))
            errors.append(None)
        except ParameterError as error:
            prepared.append(None)
            errors.append(str(error))
    ready = [case for case in prepared if case is not None]
    started = time.perf_counter()
    rows = iter(run(ready, compiled))
    per_case_s = (time.perf_counter() - started) / max(1, len(ready))
    summaries = []
    for case, error in zip(prepared, errors, strict=True):
        if case is None:
            summaries.append({"ok": False, "converged": False, "failure": error})
        else:
            summaries.append(summary(case, next(rows), per_case_s))
    return summaries


def simulation_result(setup: ScenarioSetup, case: PreparedCase, row: np.ndarray, samples: np.ndarray,
                      wall_time_s: float = math.nan) -> Any:
    """The :class:`~edt_tether.simulation.SimulationResult` a recorded case stands for: its samples,
    failure sentence, infeasible count and hand-over time from the kernel (``setup``'s own
    controller and actuator have not run)."""
    from edt_tether.simulation import SimulationResult

    ended = outcome(row)
    # Column by column, what SimulationResult.record() appends for each sample (Python floats,
    # ints and bools of the same values), without a Python call per sample.
    columns = samples.T
    result = SimulationResult(
        setup, time_s=columns[0].tolist(), states=list(map(tuple, samples[:, 1:5].tolist())),
        res_u_commanded_ohm=columns[5].tolist(), res_u_applied_ohm=columns[6].tolist(),
        x_ref_m=columns[7].tolist(), modes=columns[8].astype(int).tolist(),
        authority=(columns[9] != 0.0).tolist(), current_limited=(columns[10] != 0.0).tolist(),
        recorded_totals=ended.totals)
    result.failure = failure_sentence(case, ended)
    result.infeasible_command_count = ended.infeasible_count
    switch = ended.switch_time_s
    result.hybrid_switch_time_s = None if math.isnan(switch) else switch
    result.wall_time_s = wall_time_s
    return result
