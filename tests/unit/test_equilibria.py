"""Relative equilibria (Sec. III, Eqs. 22-27; Figs. 4a, 4b)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.equilibria import find_equilibria
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import TetherParameters

R0 = 7671.0e3
B0 = math.sqrt(29619.4**2 + 1728.2**2 + 5186.1**2) * 1e-9 * (6371.2 / 7671.0) ** 3

FIG4A_RES_U = [0.0, 10.0, 50.0, 120.0, 300.0]
FIG4B_MASS = [30.0, 100.0, 200.0, 300.0]


@pytest.mark.parametrize(("res_u", "paper_x", "paper_y"), [(10.0, 1153.0, -3597.0), (50.0, 3434.0, -3026.0)])
def test_papers_equilibria_in_quadrant_4(equilibria, res_u: float, paper_x: float, paper_y: float) -> None:
    """Sec. IV: Res_u = 10 ohm -> (1153, -3597) m, Res_u = 50 ohm -> (3434, -3026) m, m_A = 30 kg."""
    eq = equilibria.get(res_u, 4)
    assert eq.quadrant == 4
    assert eq.x_m == pytest.approx(paper_x, abs=5.0)
    assert eq.y_m == pytest.approx(paper_y, abs=5.0)
    assert eq.res_u_ohm == res_u
    assert eq.res_total_ohm == pytest.approx(res_u + 27.4e-9 * 5000 / (math.pi * 1e-6), rel=1e-12)
    np.testing.assert_array_equal(eq.state, [eq.x_m, 0.0, eq.y_m, 0.0])


@pytest.mark.parametrize("res_u", [10.0, 50.0])
def test_quadrant_3_mirrors_are_nearly_symmetric(equilibria, res_u: float) -> None:
    q3, q4 = equilibria.get(res_u, 3), equilibria.get(res_u, 4)
    assert q3.quadrant == 3 and q3.x_m < 0.0 and q3.y_m < 0.0
    assert -q3.x_m == pytest.approx(q4.x_m, rel=1e-2)
    assert q3.y_m == pytest.approx(q4.y_m, rel=1e-2)
    assert q3.current_a < 0.0 < q4.current_a  # sign of I follows x_A (Sec. II.C)
    assert abs(q3.current_a) == pytest.approx(q4.current_a, rel=1e-2)


@pytest.mark.parametrize(("res_u", "quadrant"), [(10.0, 4), (50.0, 4), (10.0, 3), (50.0, 3), (300.0, 4)])
def test_rest_accelerations_vanish(equilibria, res_u: float, quadrant: int, rest_acceleration,
                                   tether_unit_vector, omega: float) -> None:
    """Eq. (22) with the equilibrium's own T and alpha, written in the test: gravity +
    centrifugal - T u_hat / m_A = 0, relative to the gravity-gradient scale."""
    eq = equilibria.get(res_u, quadrant)
    gx, gy = rest_acceleration(eq.x_m, eq.y_m, omega)
    ux, uy = tether_unit_vector(eq.x_m, eq.y_m, eq.alpha_rad, math.copysign(1.0, eq.current_a))
    scale = math.hypot(gx, gy)
    assert abs(gx - eq.tension_n * ux / 30.0) <= 1e-9 * scale
    assert abs(gy - eq.tension_n * uy / 30.0) <= 1e-9 * scale


@pytest.mark.parametrize(("res_u", "quadrant"), [(10.0, 4), (50.0, 4), (50.0, 3), (120.0, 4)])
def test_current_satisfies_eq23(equilibria, res_u: float, quadrant: int, omega: float) -> None:
    """|I| = T / (B0 R_t) = |B0 w (R0 x + p^2 / 2) / Res| (Eq. 23), with R_t from Eq. (20)."""
    eq = equilibria.get(res_u, quadrant)
    emf_current = B0 * omega * (R0 * eq.x_m + 0.5 * (eq.x_m**2 + eq.y_m**2)) / eq.res_total_ohm
    assert eq.current_a == pytest.approx(emf_current, rel=1e-12)
    stretch = 1.0 + eq.tension_n / (70e9 * math.pi * 1e-6)
    radius = stretch * 5000.0 / (2.0 * eq.alpha_rad)
    assert abs(eq.current_a) == pytest.approx(eq.tension_n / (B0 * radius), rel=1e-10)
    chord = math.hypot(eq.x_m, eq.y_m)
    assert 2.0 * radius * math.sin(eq.alpha_rad) == pytest.approx(chord, rel=1e-10)  # Eq. (24)


@pytest.mark.parametrize("res_u", FIG4A_RES_U)
def test_fig4a_family_unstable_and_controllable(equilibria, res_u: float, omega: float) -> None:
    eq = equilibria.get(res_u, 4)
    eigenvalues = eq.linearization.eigenvalues
    # "two of the eigenvalues of A have nonnegative real parts" (Sec. IV); here strictly positive
    assert int(np.sum(eigenvalues.real > 0.0)) == 2
    assert eq.unstable
    assert eq.linearization.controllable
    # independent Kalman rank test on the time-scaled pair
    a = eq.linearization.a_matrix / omega
    b = eq.linearization.b_vector / np.linalg.norm(eq.linearization.b_vector)
    kalman = np.column_stack([np.linalg.matrix_power(a, k) @ b for k in range(4)])
    singular = np.linalg.svd(kalman, compute_uv=False)
    assert singular[-1] / singular[0] > 1e-10


@pytest.mark.parametrize("mass", FIG4B_MASS)
def test_fig4b_family_unstable_and_controllable(equilibria, mass: float) -> None:
    eq = equilibria.get(0.0, 4, mass)
    assert eq.quadrant == 4
    assert int(np.sum(eq.linearization.eigenvalues.real > 0.0)) == 2
    assert eq.linearization.controllable
    assert eq.tension_n > 0.0


def test_fig4a_closer_to_vertical_and_straighter_as_res_increases(equilibria) -> None:
    """Sec. III: "as the resistance in the circuit increases the equilibrium configuration gets
    close to the vertical and straighter"."""
    family = [equilibria.get(r, 4) for r in FIG4A_RES_U]
    slopes = [abs(e.y_m / e.x_m) for e in family]
    chords = [math.hypot(e.x_m, e.y_m) for e in family]
    alphas = [e.alpha_rad for e in family]
    assert all(a > b for a, b in zip(slopes, slopes[1:], strict=False)), slopes
    assert all(a < b for a, b in zip(chords, chords[1:], strict=False)), chords
    assert all(a > b for a, b in zip(alphas, alphas[1:], strict=False)), alphas
    assert all(c < 5000.0 for c in chords)


def test_fig4b_heavier_subsatellite_is_closer_to_vertical(equilibria) -> None:
    """A heavier A feels a larger gravity gradient for the same Lorentz load: towards e_r."""
    family = [equilibria.get(0.0, 4, m) for m in FIG4B_MASS]
    slopes = [abs(e.y_m / e.x_m) for e in family]
    assert all(a > b for a, b in zip(slopes, slopes[1:], strict=False)), slopes


def test_large_resistance_tends_to_radial_tether(equilibria) -> None:
    """Res -> infinity: "the tether is aligned along e_r, similar to a nonconductive tether"."""
    eq = equilibria.get(300.0, 4)
    assert abs(eq.y_m) / eq.x_m < 0.25
    assert eq.x_m > 0.97 * 5000.0


def test_find_equilibria_returns_both_quadrants_sorted(equilibria) -> None:
    found = find_equilibria(50.0)
    assert [e.quadrant for e in found] == [3, 4]
    assert found[1].x_m == pytest.approx(equilibria.get(50.0, 4).x_m, abs=1e-6)
    assert found[0].x_m == pytest.approx(equilibria.get(50.0, 3).x_m, abs=1e-6)


@pytest.mark.parametrize("res_u", [-1.0, -1e-9, math.nan, math.inf])
def test_invalid_resistance_rejected(res_u: float) -> None:
    with pytest.raises(ParameterError, match="res_u_ohm"):
        find_equilibria(res_u)


@pytest.mark.parametrize("quadrants", [(5,), (3, 1), (0,)])
def test_invalid_quadrant_rejected(quadrants: tuple[int, ...]) -> None:
    with pytest.raises(ParameterError, match="quadrant"):
        find_equilibria(10.0, quadrants=quadrants)


def test_equilibrium_in_quadrant_5_rejected() -> None:
    from edt_tether.model.equilibria import equilibrium_in_quadrant

    with pytest.raises(ParameterError, match="quadrant"):
        equilibrium_in_quadrant(10.0, 5)
    with pytest.raises(ParameterError, match="res_u_ohm"):
        equilibrium_in_quadrant(-10.0, 4)


# Several resistances and masses, both quadrants (Sec. IV: "two of the eigenvalues of A have
# nonnegative real parts" at every equilibrium; (A, b) controllable).
STABILITY_CASES = [(r, q, 30.0) for r in (0.0, 10.0, 50.0, 120.0, 300.0) for q in (3, 4)] + [
    (0.0, 3, 100.0), (50.0, 3, 100.0), (50.0, 4, 100.0), (0.0, 3, 300.0), (10.0, 4, 300.0)]


@pytest.mark.parametrize(("res_u", "quadrant", "mass"), STABILITY_CASES)
def test_every_equilibrium_is_a_rest_point_with_two_unstable_modes(
        equilibria, res_u: float, quadrant: int, mass: float, central_differences, omega: float) -> None:
    """Independent of the code's linearization: the model's accelerations vanish at the point, and
    the central-difference Jacobian has exactly two eigenvalues with positive real part and a
    full-rank Kalman matrix."""
    eq = equilibria.get(res_u, quadrant, mass)
    assert eq.quadrant == quadrant and (eq.x_m > 0.0) == (quadrant == 4) and eq.y_m < 0.0
    model = TetherModel(TetherParameters(subsatellite_mass_kg=mass))
    ax, ay = model.accelerations(eq.x_m, eq.y_m, 0.0, 0.0, eq.res_total_ohm)
    gravity_gradient = omega**2 * math.hypot(eq.x_m, eq.y_m)
    assert math.hypot(ax, ay) <= 1e-9 * gravity_gradient
    a_fd, b_fd = central_differences(model, eq.state, eq.res_total_ohm)
    eigenvalues = np.linalg.eigvals(a_fd)
    assert int(np.sum(eigenvalues.real > 1e-3 * np.max(np.abs(eigenvalues.real)))) == 2, eigenvalues
    assert int(np.sum(eigenvalues.real > 0.0)) == 2
    assert eq.unstable and eq.linearization.controllable
    a = a_fd / omega
    b = b_fd / np.linalg.norm(b_fd)
    singular = np.linalg.svd(np.column_stack([np.linalg.matrix_power(a, k) @ b for k in range(4)]),
                             compute_uv=False)
    assert singular[-1] / singular[0] > 1e-10


HEAVY_MASS_KG, HEAVY_RES_U_OHM = 4000.0, 100.0


def _stretched_rest_point() -> tuple[float, float, float]:
    """A rest point of the model for a 4000 kg subsatellite at Res_u = 100 ohm, found with scipy's
    root from a guess beyond the unstretched length (the tether stretches by T L / EA ~ 1.2 m)."""
    from scipy.optimize import root

    model = TetherModel(TetherParameters(subsatellite_mass_kg=HEAVY_MASS_KG))
    res_total = HEAVY_RES_U_OHM + model.inherent_resistance_ohm
    scale = model.orbital_rate_rad_s**2

    def residual(p):
        ax, ay = model.accelerations(p[0], p[1], 0.0, 0.0, res_total)
        return [ax / scale, ay / scale]

    solution = root(residual, [5001.0, -30.0], method="hybr", options={"xtol": 1e-13})
    x, y = solution.x
    current = model.evaluate(x, y, 0.0, 0.0, res_total).current_a
    return float(x), float(y), float(current)


def test_heavy_subsatellite_has_a_stretched_equilibrium() -> None:
    x, y, current = _stretched_rest_point()
    model = TetherModel(TetherParameters(subsatellite_mass_kg=HEAVY_MASS_KG))
    ax, ay = model.accelerations(x, y, 0.0, 0.0, HEAVY_RES_U_OHM + model.inherent_resistance_ohm)
    assert math.hypot(ax, ay) < 1e-12
    assert math.hypot(x, y) > 5000.0 and x > 0.0 > y  # chord longer than the unstretched tether
    assert current > 1.0  # a real equilibrium, not a co-orbital degenerate point


def test_find_equilibria_finds_the_stretched_equilibrium() -> None:
    """The scan covers chords < L only, but the Newton polish of a near-straight cell is not
    bounded by the grid and reaches the stretched root (it was missed by the earlier polish)."""
    x, y, _ = _stretched_rest_point()
    found = find_equilibria(HEAVY_RES_U_OHM, TetherParameters(subsatellite_mass_kg=HEAVY_MASS_KG), (4,))
    assert any(math.hypot(e.x_m - x, e.y_m - y) < 1e-3 for e in found)


def test_the_scan_kept_on_disk_is_the_scan(tmp_path, monkeypatch) -> None:
    """The cached file is read back as the computed scan, a damaged one is recomputed, and
    EDT_CACHE_DIR=none keeps nothing."""
    import numpy as np
    from edt_tether.model import equilibria

    monkeypatch.setenv(equilibria.CACHE_VARIABLE, str(tmp_path))
    geometry = equilibria._geometry(TetherParameters(tether_length_m=4000.0))
    equilibria._scan.cache_clear()
    computed = equilibria._scan(geometry)
    [path] = tmp_path.glob("equilibrium-scan-*.npy")
    equilibria._scan.cache_clear()
    read = equilibria._scan(geometry)
    for a, b in zip(read, computed, strict=True):
        np.testing.assert_array_equal(a, b)
    path.write_bytes(b"not a numpy file")
    equilibria._scan.cache_clear()
    for a, b in zip(equilibria._scan(geometry), computed, strict=True):
        np.testing.assert_array_equal(a, b)
    monkeypatch.setenv(equilibria.CACHE_VARIABLE, "none")
    assert equilibria._cache_file(geometry) is None
    equilibria._scan.cache_clear()
