"""TetherParameters: the paper's defaults, derived quantities and validation."""

from __future__ import annotations

import math
import re

import pytest
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import (
    IGRF2000_G10_T,
    IGRF2000_G11_T,
    IGRF2000_H11_T,
    TetherParameters,
)

# IGRF-2000 degree-1 Gauss coefficients in nT (published table), used independently of the code.
G10_NT, G11_NT, H11_NT = -29619.4, -1728.2, 5186.1


def test_defaults_are_the_papers_values(params: TetherParameters) -> None:
    assert params.orbit_radius_m == 7671.0e3  # Sec. III
    assert params.tether_length_m == 5.0e3  # Sec. III
    assert params.tether_radius_m == 1.0e-3  # "1-mm cross section"
    assert params.youngs_modulus_pa == 70.0e9  # Appendix
    assert params.resistivity_ohm_m == 27.4e-9  # Appendix
    assert params.subsatellite_mass_kg == 30.0  # Sec. III / IV
    assert params.include_quadratic_emf is True  # Eq. (14) keeps both terms


def test_inherent_resistance_is_around_43_ohm(params: TetherParameters, res_i: float) -> None:
    expected = 27.4e-9 * 5000.0 / (math.pi * 1e-6)
    assert expected == pytest.approx(43.6085, abs=1e-4)
    assert params.inherent_resistance_ohm == pytest.approx(expected, rel=1e-12)
    assert res_i == pytest.approx(expected, rel=1e-12)
    # The paper, Sec. IV: "which in this case is around 43 ohm".
    assert 43.0 <= params.inherent_resistance_ohm < 44.0


def test_area_and_axial_stiffness(params: TetherParameters) -> None:
    area = math.pi * (1e-3) ** 2
    assert params.area_m2 == pytest.approx(area, rel=1e-14)
    assert params.axial_stiffness_n == pytest.approx(70e9 * area, rel=1e-14)
    assert params.axial_stiffness_n == pytest.approx(2.19911e5, rel=1e-5)


def test_field_at_orbit_is_igrf2000_dipole(params: TetherParameters) -> None:
    b_eq = math.sqrt(G10_NT**2 + G11_NT**2 + H11_NT**2) * 1e-9
    b0 = b_eq * (6371.2 / 7671.0) ** 3
    assert b0 == pytest.approx(1.7257e-5, rel=1e-4)
    assert params.field_tesla == pytest.approx(b0, rel=1e-12)
    assert (IGRF2000_G10_T, IGRF2000_G11_T, IGRF2000_H11_T) == pytest.approx(
        (G10_NT * 1e-9, G11_NT * 1e-9, H11_NT * 1e-9), rel=1e-12)


def test_orbital_rate(params: TetherParameters, omega: float) -> None:
    assert params.orbital_rate_rad_s == pytest.approx(omega, rel=1e-13)
    # Kepler's third law: period 2 pi sqrt(R0^3 / GM) ~ 6686 s for R0 = 7671 km.
    period = 2.0 * math.pi * math.sqrt(7671.0e3**3 / 3.986004418e14)
    assert 2.0 * math.pi / params.orbital_rate_rad_s == pytest.approx(period, rel=1e-13)
    assert period == pytest.approx(6686.0, abs=1.0)


def test_max_tension_is_yield_load(params: TetherParameters) -> None:
    assert params.max_tension_n == pytest.approx(35e6 * math.pi * 1e-6, rel=1e-13)


def test_with_changes_returns_validated_copy(params: TetherParameters) -> None:
    heavier = params.with_changes(subsatellite_mass_kg=100.0)
    assert heavier.subsatellite_mass_kg == 100.0
    assert params.subsatellite_mass_kg == 30.0
    assert heavier.tether_length_m == params.tether_length_m
    with pytest.raises(ParameterError, match="subsatellite_mass_kg"):
        params.with_changes(subsatellite_mass_kg=-1.0)


@pytest.mark.parametrize("names", [("tether_lenght_m",), ("mass", "colour")])
def test_with_changes_rejects_unknown_names(params: TetherParameters, names: tuple[str, ...]) -> None:
    with pytest.raises(ParameterError, match="unknown") as info:
        params.with_changes(**{name: 1.0 for name in names})
    for name in names:
        assert name in str(info.value)


def test_parameters_are_frozen(params: TetherParameters) -> None:
    with pytest.raises(AttributeError):
        params.tether_length_m = 1.0  # type: ignore[misc]


# (field, invalid value): negative, zero, NaN, inf, out of range, wrong type.
INVALID = [
    ("subsatellite_mass_kg", -30.0),
    ("subsatellite_mass_kg", 0.0),
    ("subsatellite_mass_kg", math.nan),
    ("subsatellite_mass_kg", math.inf),
    ("subsatellite_mass_kg", 2.0e5),
    ("tether_length_m", 0.0),
    ("tether_length_m", -5000.0),
    ("tether_length_m", math.nan),
    ("tether_length_m", "5000"),
    ("orbit_radius_m", 6.0e6),
    ("orbit_radius_m", math.inf),
    ("orbit_radius_m", -math.inf),
    ("tether_radius_m", 0.0),
    ("tether_radius_m", 1.0),
    ("youngs_modulus_pa", -70e9),
    ("youngs_modulus_pa", math.nan),
    ("resistivity_ohm_m", 0.0),
    ("resistivity_ohm_m", None),
    ("yield_strength_pa", -1.0),
    ("gm_m3_s2", 0.0),
    ("field_surface_tesla", 0.0),
    ("field_surface_tesla", 1.0),
    ("field_reference_radius_m", -6371.2e3),
    ("min_current_a", -1e-7),
    ("min_current_a", 2.0),
    ("min_current_a", math.nan),
    ("tether_length_m", True),
    ("subsatellite_mass_kg", [30.0]),
]


@pytest.mark.parametrize(("name", "value"), INVALID)
def test_invalid_parameter_raises_naming_it(name: str, value: object) -> None:
    with pytest.raises(ParameterError, match=re.escape(name)) as info:
        TetherParameters(**{name: value})
    message = str(info.value)
    assert isinstance(info.value, ValueError)
    if isinstance(value, float):
        # A number outside its range: the message states the range.
        assert "must be a number in" in message
        assert re.search(r"[\[(][-0-9.e+]+, [-0-9.e+]+\]", message), message


def test_range_message_gives_bounds() -> None:
    with pytest.raises(ParameterError,
                       match=r"tether.tether_length_m = 0\.0 must be a number in \[1, 100000\] m"):
        TetherParameters(tether_length_m=0.0)
    with pytest.raises(ParameterError, match=r"subsatellite_mass_kg .*\(0, 100000\]"):
        TetherParameters(subsatellite_mass_kg=0.0)


@pytest.mark.parametrize("value", [1, "yes", None])
def test_include_quadratic_emf_must_be_bool(value: object) -> None:
    with pytest.raises(ParameterError, match="include_quadratic_emf"):
        TetherParameters(include_quadratic_emf=value)  # type: ignore[arg-type]


@pytest.mark.parametrize(("name", "value"), [("tether_length_m", 1.0), ("tether_length_m", 1.0e5),
                                             ("min_current_a", 0.0), ("subsatellite_mass_kg", 1.0e5)])
def test_range_bounds_are_accepted(name: str, value: float) -> None:
    assert getattr(TetherParameters(**{name: value}), name) == value
