"""ISA atmosphere against the standard's tables (ICAO Doc 7488) and the offset rule."""

import pytest

from deltaquad import _plant
from deltaquad.sim.atmosphere import AtmosphereParams


@pytest.mark.parametrize("h,rho,p", [(0.0, 1.2250, 101325.0), (1000.0, 1.1117, 89874.6), (5000.0, 0.73612, 54019.9),
                                     (11000.0, 0.36392, 22632.1)])
def test_isa_table(h, rho, p):
    a = AtmosphereParams(field_elevation=0.0)
    assert _plant.isa_density(a.native(), h) == pytest.approx(rho, rel=2e-4)
    assert _plant.isa_pressure(a.native(), h) == pytest.approx(p, rel=2e-4)


def test_temperature_offset_lowers_density_at_same_pressure():
    hot = AtmosphereParams(field_elevation=0.0, temperature_offset=15.0)
    assert hot.density(0.0) == pytest.approx(1.2250 * 288.15 / 303.15, rel=1e-4)


def test_field_elevation_adds_to_height():
    a = AtmosphereParams(field_elevation=222.0)
    b = AtmosphereParams(field_elevation=0.0)
    assert a.density(1.0) == pytest.approx(b.density(223.0), rel=1e-12)


def test_out_of_troposphere_rejected():
    with pytest.raises(ValueError, match="field_elevation"):
        AtmosphereParams(field_elevation=20000.0)
