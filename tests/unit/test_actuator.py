"""Potentiometer actuator between controller and circuit: range, lag, rate, quantization."""

from __future__ import annotations

import math

import pytest
from edt_tether.actuator import Potentiometer, PotentiometerConfig
from edt_tether.model.errors import ParameterError


def _config(**changes: float) -> PotentiometerConfig:
    """A potentiometer with every effect off except the ones given."""
    values = dict(min_ohm=0.0, max_ohm=1000.0, rate_limit_ohm_s=math.inf, time_constant_s=0.0,
                  quantization_ohm=0.0)
    values.update(changes)
    return PotentiometerConfig(**values)


def test_defaults_are_the_documented_potentiometer() -> None:
    """docs/control.md: 0-1000 ohm, 10 ohm/s, tau = 1 s, 0.1 ohm steps."""
    cfg = PotentiometerConfig()
    assert (cfg.min_ohm, cfg.max_ohm, cfg.rate_limit_ohm_s, cfg.time_constant_s, cfg.quantization_ohm) == (
        0.0, 1000.0, 10.0, 1.0, 0.1)


def test_ideal_passes_every_feasible_command_unchanged() -> None:
    pot = Potentiometer(PotentiometerConfig.ideal(), 10.0)
    for command in (10.0, 123456.789, 0.0, 43.21987654321, 1.0e6, 7.0):
        out = pot.update(command, 10.0)
        assert out.res_u_applied_ohm == command  # exactly: no lag, rate limit or quantization
        assert not (out.range_limited or out.rate_limited or out.rejected)
    assert pot.infeasible_count == pot.rejected_count == pot.rate_limited_count == 0


def test_ideal_clamps_a_negative_command_to_zero_and_counts_it() -> None:
    pot = Potentiometer(PotentiometerConfig.ideal(), 10.0)
    out = pot.update(-41.8, 10.0)
    assert out.res_u_applied_ohm == 0.0
    assert out.range_limited and not out.rejected
    assert pot.infeasible_count == 1
    pot.update(-1e-9, 10.0)
    pot.update(5.0, 10.0)
    assert pot.infeasible_count == 2
    assert pot.range_limited_count == 2


def test_range_clamp_above_max_is_not_infeasible() -> None:
    pot = Potentiometer(_config(min_ohm=5.0, max_ohm=200.0), 50.0)
    out = pot.update(250.0, 1.0)
    assert out.res_u_applied_ohm == 200.0 and out.range_limited
    assert pot.infeasible_count == 0
    out = pot.update(1.0, 1.0)  # below min_ohm = 5: clamped and infeasible
    assert out.res_u_applied_ohm == 5.0 and out.range_limited
    assert pot.infeasible_count == 1
    out = pot.update(120.0, 1.0)
    assert out.res_u_applied_ohm == 120.0 and not out.range_limited
    assert pot.range_limited_count == 2


def test_rate_limit() -> None:
    """10 ohm/s over 10 s periods: at most 100 ohm per update, in either direction."""
    pot = Potentiometer(_config(rate_limit_ohm_s=10.0), 0.0)
    applied = [pot.update(350.0, 10.0) for _ in range(5)]
    assert [out.res_u_applied_ohm for out in applied] == [100.0, 200.0, 300.0, 350.0, 350.0]
    assert [out.rate_limited for out in applied] == [True, True, True, False, False]
    down = pot.update(0.0, 2.5)
    assert down.res_u_applied_ohm == pytest.approx(325.0, rel=1e-15) and down.rate_limited
    assert pot.rate_limited_count == 4


def test_first_order_lag_is_the_exact_exponential() -> None:
    """w(t) = c + (w0 - c) exp(-t / tau) for a held command c, whatever the update period."""
    tau, w0, c = 7.0, 20.0, 80.0
    coarse = Potentiometer(_config(time_constant_s=tau), w0)
    fine = Potentiometer(_config(time_constant_s=tau), w0)
    for step in range(1, 6):
        out = coarse.update(c, 3.0)
        for _ in range(4):
            fine_out = fine.update(c, 0.75)
        expected = c + (w0 - c) * math.exp(-3.0 * step / tau)
        assert out.res_u_applied_ohm == pytest.approx(expected, rel=1e-13)
        assert fine_out.res_u_applied_ohm == pytest.approx(expected, rel=1e-13)
        assert not out.rate_limited


def test_lag_then_rate_limit() -> None:
    """Order of docs/control.md: the lag target is then rate limited."""
    pot = Potentiometer(_config(time_constant_s=1.0, rate_limit_ohm_s=10.0), 0.0)
    out = pot.update(1000.0, 10.0)
    # the lag alone would reach 1000 (1 - e^-10) = 999.95; the rate limit allows 100
    assert out.res_u_applied_ohm == pytest.approx(100.0, rel=1e-15) and out.rate_limited
    pot_lag_only = Potentiometer(_config(time_constant_s=1.0), 0.0)
    assert pot_lag_only.update(1000.0, 10.0).res_u_applied_ohm == pytest.approx(
        1000.0 * (1.0 - math.exp(-10.0)), rel=1e-14)


def test_quantization_of_the_reported_value_keeps_the_wiper_continuous() -> None:
    pot = Potentiometer(_config(quantization_ohm=0.5), 10.0)
    assert pot.update(12.3, 1.0).res_u_applied_ohm == pytest.approx(12.5, abs=1e-12)
    assert pot.update(12.2, 1.0).res_u_applied_ohm == pytest.approx(12.0, abs=1e-12)
    # a slow wiper (0.2 ohm per update) below one step: the reported value changes only when
    # the continuous position crosses half a step, which it could not if the wiper were rounded
    slow = Potentiometer(_config(quantization_ohm=0.5, rate_limit_ohm_s=0.2), 0.0)
    reported = [slow.update(10.0, 1.0).res_u_applied_ohm for _ in range(6)]
    positions = [0.2 * (k + 1) for k in range(6)]
    assert reported == pytest.approx([0.5 * round(p / 0.5) for p in positions], abs=1e-12)
    assert reported[-1] == pytest.approx(1.0, abs=1e-12)
    for value in reported:
        assert value / 0.5 == pytest.approx(round(value / 0.5), abs=1e-9)


@pytest.mark.parametrize("command", [math.nan, math.inf, -math.inf, None, "50"])
def test_non_finite_or_non_numeric_command_is_rejected_and_held(command) -> None:
    pot = Potentiometer(_config(), 30.0)
    pot.update(40.0, 1.0)
    out = pot.update(command, 1.0)  # type: ignore[arg-type]
    assert out.rejected and out.res_u_applied_ohm == 40.0
    assert not out.range_limited and not out.rate_limited
    assert pot.rejected_count == 1 and pot.infeasible_count == 0
    assert pot.update(45.0, 1.0).res_u_applied_ohm == 45.0  # still works


@pytest.mark.parametrize(("changes", "name"), [
    ({"min_ohm": -1.0}, "min_ohm"),
    ({"min_ohm": math.nan}, "min_ohm"),
    ({"max_ohm": 0.0}, "max_ohm"),
    ({"max_ohm": math.nan}, "max_ohm"),
    ({"rate_limit_ohm_s": 0.0}, "rate_limit_ohm_s"),
    ({"rate_limit_ohm_s": -5.0}, "rate_limit_ohm_s"),
    ({"rate_limit_ohm_s": math.nan}, "rate_limit_ohm_s"),
    ({"time_constant_s": -1.0}, "time_constant_s"),
    ({"time_constant_s": math.inf}, "time_constant_s"),
    ({"quantization_ohm": -0.1}, "quantization_ohm"),
    ({"quantization_ohm": math.nan}, "quantization_ohm"),
])
def test_invalid_configuration_rejected_naming_the_field(changes: dict, name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        PotentiometerConfig(**changes)


@pytest.mark.parametrize("initial", [-1.0, 1000.5, math.nan])
def test_initial_position_must_be_in_range(initial: float) -> None:
    with pytest.raises(ParameterError, match="initial_ohm"):
        Potentiometer(PotentiometerConfig(), initial)
