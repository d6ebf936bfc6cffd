"""Tube laws and blood: pressure, area, wave speed, pressure integral, invariants."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from cosim.core.errors import InputError
from cosim.physics import ArteryLaw, Blood, VeinLaw
from cosim.physics import tube_laws as tl
from cosim.physics.vein_invariant import vein_J

RHO = 1060.0
CASES = [(tl.ARTERY, 3e-4, 4.5e6, 0.0), (tl.VEIN, 2e-4, 300.0, 500.0)]


@pytest.mark.parametrize("law,A0,k,P0", CASES)
def test_area_inverts_pressure(law, A0, k, P0):
    for alpha in (0.15, 0.5, 0.9, 1.0, 1.2, 1.6):
        A = alpha * A0
        p = tl.pressure(law, A, A0, k, P0)
        assert tl.area(law, p, A0, k, P0) == pytest.approx(A, rel=1e-13)


@pytest.mark.parametrize("law,A0,k,P0", CASES)
def test_wave_speed_and_pressure_integral_are_consistent(law, A0, k, P0):
    """c^2 = (A/rho) dp/dA (finite differences) and dPi/dA = c^2."""
    for alpha in (0.2, 0.7, 1.0, 1.4):
        A = alpha * A0
        h = 1e-6 * A
        dp = (tl.pressure(law, A + h, A0, k, P0) - tl.pressure(law, A - h, A0, k, P0)) / (2 * h)
        c2 = tl.wave_speed2(law, A, A0, k, RHO)
        assert c2 == pytest.approx(A / RHO * dp, rel=1e-7)
        dpi = (tl.pressure_integral(law, A + h, A0, k, RHO)
               - tl.pressure_integral(law, A - h, A0, k, RHO)) / (2 * h)
        assert dpi == pytest.approx(c2, rel=1e-7)


def test_artery_gamma_is_two_thirds_of_c2():
    """ERRATA item 2: gamma^2 = beta sqrt(A) / (3 rho) = (2/3) c^2."""
    A, A0, beta = 3.3e-4, 3e-4, 4.5e6
    g2 = tl.pressure_integral(tl.ARTERY, A, A0, beta, RHO) / A
    assert g2 == pytest.approx(beta * math.sqrt(A) / (3 * RHO), rel=1e-14)
    assert g2 == pytest.approx(2 / 3 * tl.wave_speed2(tl.ARTERY, A, A0, beta, RHO), rel=1e-14)


def test_vein_gamma_positive_above_eps_and_zero_at_eps():
    A0, K = 2e-4, 300.0
    assert tl.pressure_integral(tl.VEIN, tl.VEIN_EPS * A0, A0, K, RHO) == pytest.approx(0, abs=1e-18)
    for alpha in np.linspace(tl.VEIN_EPS * 1.01, 3.0, 50):
        assert tl.pressure_integral(tl.VEIN, alpha * A0, A0, K, RHO) > 0


@pytest.mark.parametrize("law,A0,k,P0", CASES)
def test_invariant_integral_against_quadrature(law, A0, k, P0):
    for alpha in (0.12, 0.4, 0.8, 1.0, 1.3, 2.0):
        A = alpha * A0
        ref = quad(lambda a: math.sqrt(tl.wave_speed2(law, a, A0, k, RHO)) / a, A0, A,
                   epsabs=1e-13, epsrel=1e-13, limit=200)[0]
        assert tl.invariant_integral(law, A, A0, k, RHO) == pytest.approx(ref, rel=1e-10, abs=1e-12)


def test_vein_table_accuracy():
    for alpha in np.geomspace(0.051, 3.99, 40):
        ref = quad(lambda s: math.sqrt(10 * s**10 + 1.5 * s**-1.5) / s, 1.0, alpha,
                   epsabs=1e-13, epsrel=1e-13, limit=200)[0]
        assert vein_J(alpha) == pytest.approx(ref, rel=1e-11, abs=1e-12)
    assert math.isnan(vein_J(10.0)) and math.isnan(vein_J(0.01))


def test_beta_from_wall_matches_boileau():
    A0 = math.pi * 0.01**2
    beta = ArteryLaw.beta_from_wall(4e5, 1.5e-3, A0)
    assert beta == pytest.approx(4 / 3 * math.sqrt(math.pi) * 4e5 * 1.5e-3 / A0)
    c0 = math.sqrt(beta * math.sqrt(A0) / (2 * 1050))
    assert c0 == pytest.approx(6.17, abs=0.01)


def test_friction_coefficient():
    b = Blood(rho=1050, mu=0.004, profile_order=9)
    assert b.K_f == pytest.approx(22 * math.pi * 0.004 / 1050)
    assert Blood(rho=1050, mu=0.004, friction=1e-3).K_f == 1e-3


@pytest.mark.parametrize("cls,kw", [(ArteryLaw, {}), (VeinLaw, {})])
def test_bad_law_parameters(cls, kw):
    with pytest.raises(InputError, match="reference area"):
        cls([1e-4, -1e-4], 1.0, 0.0)
    with pytest.raises(InputError, match="must be positive"):
        cls(1e-4, 0.0, 0.0)
    with pytest.raises(InputError, match="not finite"):
        cls(1e-4, np.nan, 0.0)
