"""Equation of state (5), with and without the dilatancy strain (D16)."""
import pytest

from psph.physics.eos import pressure, pressure_dilatant

RHO0, B = 1722.5, 1722.5 * 20.0 ** 2


def test_eos_both_branches():
    assert pressure(RHO0 * 1.01, RHO0, B) == pytest.approx(B * 0.01)
    assert pressure(RHO0, RHO0, B) == 0.0
    assert pressure(RHO0 * 0.9, RHO0, B) == 0.0


def test_eos_plastic_dilation_raises_pressure():
    # a plastically dilated particle (e_d > 0) is elastically compressed at rho0 already
    assert pressure_dilatant(RHO0, RHO0, B, 0.02) == pytest.approx(B * 0.02)
    assert pressure_dilatant(RHO0 * 0.99, RHO0, B, 0.02) == pytest.approx(B * 0.01)
    assert pressure_dilatant(RHO0 * 0.97, RHO0, B, 0.02) == 0.0
