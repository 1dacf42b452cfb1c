"""Battery model against its own physics: sag = I R, energy = int V I dt, the state of
charge falls as the capacity says, an empty pack ends the run; 9.5 Wh rated."""

import numpy as np
import pytest

from deltaquad import _plant
from deltaquad.sim.battery import BatteryParams


def test_rated_energy_is_the_thesis_9_5_Wh():
    assert BatteryParams().energy_Wh == pytest.approx(9.5, rel=0.01)


def test_sag_equals_current_times_resistance():
    b = BatteryParams()
    p = b.native()
    for amps in (0.0, 5.0, 20.0, 40.0):
        v, soc, _, i, _ = _plant.battery_run(p, np.full(10, amps), 1e-3)
        ocv = _plant.battery_ocv(p, soc[-2])
        assert ocv - v[-1] == pytest.approx(i[-1] * b.resistance, rel=1e-9, abs=1e-12)
        assert i[-1] == pytest.approx(amps + b.avionics_current)


def test_energy_is_integral_of_v_times_i_and_soc_follows_capacity():
    b = BatteryParams()
    rng = np.random.default_rng(3)
    dt = 1e-3
    current = 15 + 5 * np.sin(np.arange(60000) * dt * 3) + rng.normal(0, 1, 60000)
    v, soc, e, i, n = _plant.battery_run(b.native(), current, dt)
    assert n == len(current)
    assert e[-1] == pytest.approx(np.sum(v * i) * dt, rel=1e-9)
    assert 1 - soc[-1] == pytest.approx(np.sum(i) * dt / (3600 * b.capacity_Ah), rel=1e-9)


def test_empty_battery_stops_at_the_capacity():
    b = BatteryParams(v_cutoff_cell=2.0)  # cut-off out of the way: run soc to zero
    amps = 30.0
    dt = 1e-2
    n = 20000
    _, soc, _, _, k = _plant.battery_run(b.native(), np.full(n, amps), dt)
    t_expected = 3600 * b.capacity_Ah / (amps + b.avionics_current)
    assert k * dt == pytest.approx(t_expected, abs=2 * dt)
    assert np.isnan(soc[k:]).all()


def test_voltage_cutoff_ends_the_run_under_heavy_load():
    b = BatteryParams()
    _, _, _, _, k = _plant.battery_run(b.native(), np.full(100000, 40.0), 1e-2)
    assert k < 100000
    _, soc, _, _, _ = _plant.battery_run(b.native(), np.full(k - 30, 40.0), 1e-2)
    assert soc[-1] > 0  # ended by the loaded cut-off, before soc reached zero


def test_battery_params_validated():
    with pytest.raises(ValueError, match="BatteryParams.soc_initial"):
        BatteryParams(soc_initial=1.2)
    with pytest.raises(ValueError, match="non-decreasing"):
        BatteryParams(ocv=(3.0, 3.5, 3.4, 3.7, 3.8, 3.8, 3.9, 3.9, 4.0, 4.1, 4.2))
