"""A campaign SPEC: a base scenario, a grid and random samples, checked, turned into cases.

.. code-block:: yaml

    base:                        # a scenario (the keys of scenario files, nested or dotted)
      controller: linear
      from_res_u_ohm: 10
      to_res_u_ohm: 10
    grid:                        # dotted key -> values (cartesian product, in this order)
      initial_offset_m.0: [-100, 0, 100]
      quadrant: [3, 4]
    samples:                     # Monte Carlo draws, combined with every grid point
      count: 50
      seed: 7
      vary:
        tether.subsatellite_mass_kg: {normal: [30, 1]}
        initial_offset_m.1: {uniform: [-50, 50]}
        actuator: {choice: [ideal, potentiometer]}
    chunk_size: 200              # optional: cases per task (resumption unit)

Case ``i`` is grid point ``i // count`` and sample ``i % count`` (``count`` 1 without
samples). Sample ``s`` draws its values, in the order of ``vary``, from a generator seeded
with ``[seed, s]`` (numpy's PCG64): every grid point sees the same draws (common random
numbers), and a case's values depend on neither the chunking, the workers nor the order.
Every value, given or drawn, is checked like a scenario value before any case runs; a
SPEC with an unknown key, a bad distribution, an empty grid or a value out of range is
refused with one line naming the key.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from edt_tether.model.errors import ParameterError
from edt_tether.scenario import Scenario
from edt_tether.settings import Setting, flatten, nest, setting

DISTRIBUTIONS = ("uniform", "normal", "choice")
DEFAULT_CHUNK_SIZE = 200
#: Largest campaign: cases are checked and their scenarios kept in memory.
MAX_CASES = 10_000_000
_TOP_KEYS = ("base", "grid", "samples", "chunk_size")
_SAMPLE_KEYS = ("count", "seed", "vary")


@dataclass(frozen=True)
class Draw:
    """How one key is drawn: ``uniform`` [lo, hi), ``normal`` (mean, sd) or ``choice`` of values."""

    key: str
    distribution: str
    arguments: tuple[Any, ...]

    def sample(self, rng: np.random.Generator) -> Any:
        if self.distribution == "uniform":
            return float(rng.uniform(self.arguments[0], self.arguments[1]))
        if self.distribution == "normal":
            return float(rng.normal(self.arguments[0], self.arguments[1]))
        return self.arguments[int(rng.integers(len(self.arguments)))]


@dataclass(frozen=True)
class CampaignSpec:
    """A checked SPEC (see the module docstring)."""

    base: dict[str, Any]
    """The base scenario, dotted keys."""
    grid: tuple[tuple[str, tuple[Any, ...]], ...]
    count: int
    seed: int
    draws: tuple[Draw, ...]
    chunk_size: int

    @property
    def grid_points(self) -> int:
        return math.prod(len(values) for _, values in self.grid)

    @property
    def cases(self) -> int:
        return self.grid_points * self.count

    @property
    def varied_keys(self) -> list[str]:
        """The keys that differ between cases: the grid's, then the samples'."""
        return [key for key, _ in self.grid] + [draw.key for draw in self.draws]

    def to_dict(self) -> dict[str, Any]:
        """The SPEC in canonical form (what :func:`parse_spec` reads back, and what is hashed)."""
        spec: dict[str, Any] = {"base": dict(sorted(self.base.items())),
                                "grid": {key: list(values) for key, values in self.grid},
                                "chunk_size": self.chunk_size}
        if self.draws:
            spec["samples"] = {"count": self.count, "seed": self.seed,
                               "vary": {d.key: {d.distribution: list(d.arguments)} for d in self.draws}}
        return json.loads(json.dumps(spec))

    @property
    def digest(self) -> str:
        """SHA-256 of the canonical SPEC without ``chunk_size`` (which changes no result)."""
        spec = self.to_dict()
        spec.pop("chunk_size")
        return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()

    def values(self, case: int) -> dict[str, Any]:
        """The varied keys' values of case ``case`` (dotted key -> value)."""
        if not 0 <= case < self.cases:
            raise IndexError(f"case {case} is not in [0, {self.cases})")
        point, sample = divmod(case, self.count)
        values: dict[str, Any] = {}
        for key, options in reversed(self.grid):
            point, index = divmod(point, len(options))
            values[key] = options[index]
        values = {key: values[key] for key, _ in self.grid}
        if self.draws:
            rng = np.random.default_rng([self.seed, sample])
            for draw in self.draws:
                values[draw.key] = draw.sample(rng)
        return values

    def scenario(self, case: int) -> Scenario:
        """Case ``case``'s scenario: the base with its values applied, checked."""
        return build_scenario(self.base, self.values(case))

    def scenarios(self, start: int = 0, stop: int | None = None) -> Iterator[tuple[int, Scenario]]:
        for case in range(start, self.cases if stop is None else stop):
            yield case, self.scenario(case)


def build_scenario(base: Mapping[str, Any], values: Mapping[str, Any]) -> Scenario:
    """The base scenario (dotted keys) with ``values`` (dotted keys, ``key.N`` for element N
    of a list key) applied."""
    flat = dict(base)
    for key, value in values.items():
        name, index = _split_index(key)
        if index is None:
            flat[name] = value
        else:
            current = list(flat.get(name, _default(name)))
            current[index] = value
            flat[name] = current
    return Scenario.from_dict(nest(flat))


def _default(key: str) -> Any:
    """The default value of a scenario key (from :class:`Scenario`)."""
    return _defaults()[key]


@functools.cache
def _defaults() -> dict[str, Any]:
    return flatten(Scenario().to_dict())


def _split_index(key: str) -> tuple[str, int | None]:
    """``initial_offset_m.1`` -> (``initial_offset_m``, 1); other keys -> (key, None)."""
    name, _, last = key.rpartition(".")
    if name and last.isdigit():
        return name, int(last)
    return key, None


def _element_setting(key: str, where: str) -> Setting:
    """The setting of a dotted key, or of one element of a list key."""
    name, index = _split_index(key)
    try:
        definition = setting(name)
    except ParameterError:
        raise ParameterError(f"{where}: unknown scenario key {key!r}") from None
    if index is None:
        return definition
    if definition.kind is not list:
        raise ParameterError(f"{where}: {name} is not a list, so {key!r} names no element")
    if index >= definition.length:
        raise ParameterError(f"{where}: {name} has {definition.length} elements, so {key!r} names none")
    return Setting(key, float, definition.description, definition.unit, definition.low, definition.high,
                   definition.low_open, definition.high_open)


def _mapping(value: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ParameterError(f"{where} must be a mapping, got {value!r}")
    return value


def _integer(value: Any, where: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ParameterError(f"{where} = {value!r} must be an integer in [{low}, {high}]")
    return value


def parse_spec(document: Any, check_cases: bool = True) -> CampaignSpec:
    """A :class:`CampaignSpec` from a SPEC mapping (YAML/JSON), checked.

    With ``check_cases`` every case's scenario is built and checked, so that a drawn value out
    of range is refused before anything runs (one line naming the key and the case).

    Raises
    ------
    ParameterError
        One line naming the offending key.
    """
    document = _mapping(document, "the SPEC")
    unknown = [key for key in document if key not in _TOP_KEYS]
    if unknown:
        raise ParameterError(f"unknown SPEC key {unknown[0]!r} (the keys are {', '.join(_TOP_KEYS)})")
    base_values = _mapping(document.get("base", {}) or {}, "base")
    try:
        base_scenario = Scenario.from_dict(base_values, where="base.")
    except ParameterError as error:
        raise ParameterError(str(error)) from None
    canonical = flatten(base_scenario.to_dict())
    base = {key: canonical[key] for key in flatten(dict(base_values))}
    grid = []
    for key, values in _mapping(document.get("grid", {}) or {}, "grid").items():
        definition = _element_setting(key, f"grid.{key}")
        if not isinstance(values, list):
            raise ParameterError(f"grid.{key} must be a list of values, got {values!r}")
        if not values:
            raise ParameterError(f"grid.{key} is an empty list: the campaign would have no case")
        grid.append((key, tuple(definition.validate(value, f"grid.{key}") for value in values)))
    count, seed, draws = 1, 0, []
    samples = document.get("samples")
    if samples is not None:
        samples = _mapping(samples, "samples")
        unknown = [key for key in samples if key not in _SAMPLE_KEYS]
        if unknown:
            raise ParameterError(f"unknown key samples.{unknown[0]} (the keys are {', '.join(_SAMPLE_KEYS)})")
        count = _integer(samples.get("count"), "samples.count", 1, MAX_CASES)
        seed = _integer(samples.get("seed", 0), "samples.seed", 0, 2**63 - 1)
        vary = _mapping(samples.get("vary"), "samples.vary")
        if not vary:
            raise ParameterError("samples.vary is empty: give at least one key to draw")
        for key, distribution in vary.items():
            draws.append(_draw(key, distribution))
    keys = [key for key, _ in grid] + [draw.key for draw in draws]
    repeated = sorted({key for key in keys if keys.count(key) > 1})
    if repeated:
        raise ParameterError(f"{repeated[0]} is both in grid and in samples.vary (or twice)")
    chunk_size = _integer(document.get("chunk_size", DEFAULT_CHUNK_SIZE), "chunk_size", 1, 1_000_000)
    spec = CampaignSpec(base, tuple(grid), count, seed, tuple(draws), chunk_size)
    if spec.cases > MAX_CASES:
        raise ParameterError(f"the SPEC has {spec.cases} cases; at most {MAX_CASES} are allowed")
    if check_cases:
        check_every_case(spec)
    return spec


def _draw(key: str, distribution: Any) -> Draw:
    where = f"samples.vary.{key}"
    definition = _element_setting(key, where)
    distribution = _mapping(distribution, where)
    if len(distribution) != 1 or next(iter(distribution)) not in DISTRIBUTIONS:
        raise ParameterError(f"{where} must be one of {{uniform: [lo, hi]}}, {{normal: [mean, sd]}}, "
                             f"{{choice: [values]}}, got {dict(distribution)!r}")
    kind, arguments = next(iter(distribution.items()))
    if not isinstance(arguments, list) or not arguments:
        raise ParameterError(f"{where}.{kind} must be a non-empty list, got {arguments!r}")
    if kind == "choice":
        return Draw(key, kind, tuple(definition.validate(value, f"{where}.choice") for value in arguments))
    if definition.kind is not float:
        raise ParameterError(f"{where}: {kind} draws numbers, but {key} is {definition.allowed()}; "
                             "use choice")
    numbers = [v for v in arguments if not isinstance(v, bool) and isinstance(v, (int, float))]
    if len(arguments) != 2 or len(numbers) != 2 or not all(math.isfinite(v) for v in numbers):
        raise ParameterError(f"{where}.{kind} must be two finite numbers, got {arguments!r}")
    low, high = (float(v) for v in numbers)
    if kind == "uniform" and not low < high:
        raise ParameterError(f"{where}.uniform = {arguments!r}: lo must be below hi")
    if kind == "normal" and not high > 0.0:
        raise ParameterError(f"{where}.normal = {arguments!r}: the standard deviation must be > 0")
    if kind == "uniform":
        definition.validate(low, f"{where}.uniform lo")
        definition.validate(high, f"{where}.uniform hi")
    return Draw(key, kind, (low, high))


def check_every_case(spec: CampaignSpec) -> None:
    """Build every case's scenario: a drawn or combined value that is not allowed is an error
    naming the key that produced it and the case."""
    sources = {key: f"grid.{key}" for key, _ in spec.grid}
    sources.update({draw.key: f"samples.vary.{draw.key}" for draw in spec.draws})
    for case in range(spec.cases):
        values = spec.values(case)
        try:
            build_scenario(spec.base, values)
        except ParameterError as error:
            message = str(error)
            mentioned = [(message.find(_split_index(key)[0]), key) for key in sources
                         if _split_index(key)[0] in message]
            where = sources[min(mentioned)[1]] if mentioned else "base"
            raise ParameterError(f"{where}: case {case} ({_shown(values)}): {message}") from None


def _shown(values: Mapping[str, Any]) -> str:
    return ", ".join(f"{key} = {value:.6g}" if isinstance(value, float) else f"{key} = {value!r}"
                     for key, value in values.items())
