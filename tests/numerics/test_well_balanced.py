"""Verification 1: a vessel at rest with tapering and stepwise changes of beta/K and A0 stays at rest."""

import numpy as np
import pytest

from cosim.model.boundary_conditions import Closed, Pressure
from cosim.physics.blood import Blood
from cosim.solve.solver import VesselSolver
from cosim.model.vessel import Vessel

BLOOD = Blood(rho=1060.0, mu=0.004)
STEPS = 10_000


def tapered_stepped_artery(inclination=0.0):
    # radius tapers 6 -> 3 mm; stiffened segment (beta x 3) in the middle; a stenosis-like
    # step of A0 (x 0.5) over the last fifth
    A0 = lambda x: np.pi * (6e-3 - 3e-3 * x / 0.2) ** 2 * np.where(x > 0.16, 0.5, 1.0)  # noqa
    beta = lambda x: np.where((x > 0.06) & (x < 0.1), 3.0, 1.0) * 2e6  # noqa
    return Vessel.artery("tapered", 0.2, 1e-3, A0, beta, inclination=inclination)


def tapered_stepped_vein(inclination=0.0):
    A0 = lambda x: 1.5e-4 * (1 + 1.5 * x / 0.2) * np.where(x > 0.12, 0.6, 1.0)  # noqa
    K = lambda x: np.where(x > 0.05, 40.0, 20.0)  # noqa
    return Vessel.vein("vein", 0.2, 1e-3, A0, K, inclination=inclination)


@pytest.mark.parametrize("make,p_rest", [(tapered_stepped_artery, 1.0e4),
                                         (tapered_stepped_artery, 0.0),
                                         (tapered_stepped_vein, 15.0),
                                         (tapered_stepped_vein, -5.0)])
@pytest.mark.parametrize("order", [1, 2])
def test_rest_state_is_preserved(make, p_rest, order):
    v = make()
    assert not np.all(v.law.A0 == v.law.A0[0]) and not np.all(v.law.k == v.law.k[0])
    s = VesselSolver(v, BLOOD, Closed(), Pressure(p_rest), order=order,
                     initial_pressure=p_rest, dt=2e-5)
    A_init = s.A.copy()
    s.advance(STEPS)
    # round-off only: velocities of 1e-12 m/s and relative area changes of 1e-13
    assert np.max(np.abs(s.Q / s.A)) < 1e-12
    assert np.max(np.abs(s.A / A_init - 1)) < 1e-13
    assert s.t == pytest.approx(STEPS * 2e-5, rel=1e-15)


@pytest.mark.parametrize("make,p_bottom", [(tapered_stepped_artery, 1.0e4),
                                           (tapered_stepped_vein, 400.0)])
@pytest.mark.parametrize("order", [1, 2])
def test_hydrostatic_rest_state_in_an_inclined_vessel(make, p_bottom, order):
    """Gravity: p + rho g z uniform is a rest state of the inclined vessel."""
    theta = 0.5
    v = make(inclination=theta)
    p = p_bottom - BLOOD.rho * v.g * np.sin(theta) * v.x
    s = VesselSolver(v, BLOOD, Closed(), Closed(), order=order, initial_pressure=p, dt=2e-5)
    A_init = s.A.copy()
    s.advance(STEPS)
    assert np.max(np.abs(s.Q / s.A)) < 1e-11
    assert np.max(np.abs(s.A / A_init - 1)) < 1e-12


def test_a_scheme_without_hydrostatic_reconstruction_would_not_rest():
    """Control: the same rest state evaluated with naive face states moves (the test can fail)."""
    v = tapered_stepped_artery()
    s = VesselSolver(v, BLOOD, Closed(), Closed(), order=1, initial_pressure=1e4, dt=2e-5)
    s.fgen[:] = False   # disable the reconstruction: plain kinetic fluxes across jumps
    s.advance(100)
    assert np.max(np.abs(s.Q / s.A)) > 1e-4
