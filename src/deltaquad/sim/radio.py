"""Radio link parameters (mirror of ``dqp::RadioParams``, ``plant/include/dqp/radio.hpp``).

Setpoint packets at rate_hz, each lost with probability ``loss`` (independent) or
delivered after latency + U(0, jitter); the vehicle keeps the last setpoint and counts
the lost packets from sequence gaps.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import _plant
from ..params import param
from ._mirror import check_nonneg, check_range, check_rate, fail, to_native


@dataclass(frozen=True)
class RadioParams:
    rate_hz: float = param(100.0, "Hz", "assumed: Crazyradio PA setpoint stream, as in the Crazyflie client")
    latency: float = param(0.004, "s", "assumed: USB + 2.4 GHz round of the Crazyradio (~2-5 ms)")
    jitter: float = param(0.002, "s", "assumed: uniform extra delay from retransmissions")
    loss: float = param(0.02, "-", "assumed: 2 % packet loss indoors with ack/retry exhausted")

    def __post_init__(self) -> None:
        check_rate(self, "rate_hz")
        check_nonneg(self, "latency")
        check_nonneg(self, "jitter")
        if self.latency + self.jitter > 0.5:
            raise fail(self, "latency", self.latency, "with jitter <= 0.5 s (the in-flight queue's length)")
        check_range(self, "loss", 0.0, 1.0)

    def native(self) -> _plant.RadioParams:
        return to_native(self, _plant.RadioParams())
