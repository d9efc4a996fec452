"""Physical parameters of the tether system, with the paper's values as defaults.

All values are SI. The defaults reproduce the paper's Sec. III and Appendix: R0 = 7671 km,
L = 5 km, an aluminium tether of 1 mm radius (Res_i = resistivity L / area = 43.6 ohm, the
paper's "around 43 ohm"), E = 70 GPa, m_A = 30 kg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from edt_tether.model.errors import ParameterError

#: Earth's gravitational parameter GM (m^3/s^2), WGS-84 value.
GM_EARTH_M3_S2 = 3.986004418e14
#: Reference radius of the IGRF model (m).
IGRF_REFERENCE_RADIUS_M = 6371.2e3
#: IGRF-2000 degree-1 Gauss coefficients (T).
IGRF2000_G10_T = -29619.4e-9
IGRF2000_G11_T = -1728.2e-9
IGRF2000_H11_T = 5186.1e-9
#: Magnitude of the IGRF-2000 dipole at the reference radius, on the dipole equator (T).
IGRF2000_DIPOLE_T = math.sqrt(IGRF2000_G10_T**2 + IGRF2000_G11_T**2 + IGRF2000_H11_T**2)

@dataclass(frozen=True)
class TetherParameters:
    """Parameters of the massless flexible electrodynamic tether (paper, Sec. II-III).

    Parameters
    ----------
    orbit_radius_m : radius R0 of B's circular equatorial orbit (m).
    tether_length_m : unstretched tether length L (m).
    tether_radius_m : radius of the tether's circular cross section (m).
    youngs_modulus_pa : Young's modulus E (Pa), Eq. (2).
    resistivity_ohm_m : resistivity of the conductor (ohm m), Appendix.
    yield_strength_pa : stress at which the aluminium tether yields (Pa). Tension above
        yield_strength * area is outside the model: the solver raises StraightTetherError.
        Default 35 MPa, annealed commercially pure aluminium (1100-O).
    subsatellite_mass_kg : mass m_A of the subsatellite (kg).
    gm_m3_s2 : Earth's gravitational parameter (m^3/s^2).
    field_surface_tesla : dipole field magnitude on the magnetic equator at the reference
        radius (T). Default: the IGRF-2000 dipole sqrt(g10^2 + g11^2 + h11^2).
    field_reference_radius_m : radius at which ``field_surface_tesla`` holds (m).
    include_quadratic_emf : keep the second term (1/2) w p_AB^2 of Eq. (14) (default True).
    min_current_a : below this |I| (A) the model raises ZeroCurrentError.
    max_current_a : the plasma contactor's current limit |I| <= I_max (A); 0: no limit.

    Allowed values: :data:`edt_tether.settings.TETHER` (the one definition of each).
    """

    orbit_radius_m: float = 7671.0e3
    tether_length_m: float = 5.0e3
    tether_radius_m: float = 1.0e-3
    youngs_modulus_pa: float = 70.0e9
    resistivity_ohm_m: float = 27.4e-9
    yield_strength_pa: float = 35.0e6
    subsatellite_mass_kg: float = 30.0
    gm_m3_s2: float = GM_EARTH_M3_S2
    field_surface_tesla: float = IGRF2000_DIPOLE_T
    field_reference_radius_m: float = IGRF_REFERENCE_RADIUS_M
    include_quadratic_emf: bool = True
    min_current_a: float = 1.0e-7
    max_current_a: float = 0.0

    def __post_init__(self) -> None:
        from edt_tether.settings import TETHER

        for setting in TETHER:
            object.__setattr__(self, setting.leaf, setting.validate(getattr(self, setting.leaf)))

    def with_changes(self, **changes: float) -> TetherParameters:
        """Return a copy with some parameters replaced (validated again)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ParameterError(f"unknown tether parameter(s): {', '.join(sorted(unknown))}")
        return replace(self, **changes)

    @property
    def current_limit_a(self) -> float:
        """|I| the laws must not exceed (A): ``max_current_a``, or inf without a limit."""
        return self.max_current_a if self.max_current_a > 0.0 else math.inf

    @property
    def area_m2(self) -> float:
        """Cross-section area of the tether (m^2)."""
        return math.pi * self.tether_radius_m**2

    @property
    def axial_stiffness_n(self) -> float:
        """EA, the tether's axial stiffness (N), Eq. (2)."""
        return self.youngs_modulus_pa * self.area_m2

    @property
    def inherent_resistance_ohm(self) -> float:
        """Res_i = resistivity * L / area (ohm), paper's Appendix."""
        return self.resistivity_ohm_m * self.tether_length_m / self.area_m2

    @property
    def max_tension_n(self) -> float:
        """Largest tension the model accepts: the tether's yield load (N)."""
        return self.yield_strength_pa * self.area_m2

    @property
    def orbital_rate_rad_s(self) -> float:
        """Angular rate w of B's circular orbit (rad/s)."""
        return math.sqrt(self.gm_m3_s2 / self.orbit_radius_m**3)

    @property
    def field_tesla(self) -> float:
        """B0 = B_eq (a / R0)^3: the non-tilted dipole's field at the orbit (T)."""
        return self.field_surface_tesla * (self.field_reference_radius_m / self.orbit_radius_m) ** 3
