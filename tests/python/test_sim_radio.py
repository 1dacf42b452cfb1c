"""Radio link: packet-loss rate against its setting (within 3 sigma), the vehicle's
lost count against the packets dropped in the air, latency and jitter bounds."""

import math

import pytest

from deltaquad import _plant
from deltaquad.sim.radio import RadioParams


@pytest.mark.parametrize("loss", [0.02, 0.1, 0.3])
def test_loss_rate_within_3_sigma(loss):
    p = RadioParams(loss=loss)
    dt = 1e-3
    r = _plant.radio_run(p.native(), 2_000_000, dt, 42)  # 2000 s, 200 000 packets
    n = r["sent"]
    rate = r["dropped_in_air"] / n
    z = (rate - loss) / math.sqrt(loss * (1 - loss) / n)
    assert abs(z) < 3, z
    # the vehicle counts the packets that did not arrive from sequence gaps: all of them
    # but a trailing run of losses that no later packet has revealed yet
    assert 0 <= r["dropped_in_air"] - r["lost_seen"] <= 10
    assert r["received"] + r["dropped_in_air"] + r["in_flight"] == n


def test_delay_within_latency_plus_jitter():
    p = RadioParams(latency=0.01, jitter=0.005, loss=0.0)
    r = _plant.radio_run(p.native(), 100_000, 1e-3, 1)
    assert 0.01 - 1e-9 <= r["max_delay"] <= 0.015 + 1e-3 + 1e-9


def test_reordering_counts_late_not_lost():
    p = RadioParams(rate_hz=500.0, latency=0.001, jitter=0.02, loss=0.0)
    r = _plant.radio_run(p.native(), 200_000, 1e-3, 3)
    assert r["late"] > 0
    assert r["lost_seen"] == 0


def test_seeded():
    p = RadioParams(loss=0.2).native()
    assert _plant.radio_run(p, 10000, 1e-3, 9) == _plant.radio_run(p, 10000, 1e-3, 9)
    assert _plant.radio_run(p, 10000, 1e-3, 9) != _plant.radio_run(p, 10000, 1e-3, 10)
