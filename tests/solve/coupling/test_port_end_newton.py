"""The port ends' own Newtons (cosim.numerics.ports: _artery_port_end in A^(1/4), _port_end_from
for veins, both from the end's last state) solve the same end condition as the general end
Newton (cosim.numerics.ends.end_state), to round-off."""

import math

import numpy as np
import pytest

from cosim.numerics.codes import END_PORT_P, END_PORT_Q, PAR_A, PAR_REF, PAR_SLOPE
from cosim.numerics.ends import end_state
from cosim.numerics.ports import _artery_port_end, _port_end_from
from cosim.physics.tube_laws import ARTERY, VEIN, pressure, wave_speed2

RHO = 1060.0


def _cases(kind, n=200, seed=7):
    """Random artery ends (carotid to aorta sizes) at a port with an affine condition whose
    intercept is near the response at the edge state (a step's change): (side, A_e, u_e, A0,
    beta, P0, y0, slope, ref)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        A0 = 10.0 ** rng.uniform(-5.5, -3.3)
        beta = 2.0 * RHO * rng.uniform(3.0, 12.0) ** 2 / math.sqrt(A0)   # c0 3-12 m/s
        P0 = rng.uniform(0.0, 1.0e4)
        side = float(rng.choice((-1.0, 1.0)))
        A_e = A0 * rng.uniform(0.7, 1.6)
        u_e = side * rng.uniform(-0.3, 1.2)
        q = side * A_e * u_e
        p = pressure(ARTERY, A_e, A0, beta, P0)
        if kind == END_PORT_P:
            slope = 10.0 ** rng.uniform(6.5, 9.5)               # R_p [Pa s/m^3]
            y0, ref = p * rng.uniform(0.98, 1.02), q * rng.uniform(0.95, 1.05)
        else:
            slope = 10.0 ** rng.uniform(-10.0, -7.0)            # dQ/dP [m^3/(s Pa)]
            y0, ref = q * rng.uniform(0.95, 1.05), p * rng.uniform(0.98, 1.02)
        yield side, A_e, u_e, A0, beta, P0, y0, slope, ref


@pytest.mark.parametrize("kind", [END_PORT_P, END_PORT_Q])
def test_the_artery_port_newton_agrees_with_the_general_one_to_round_off(kind):
    solved = 0
    for side, A_e, u_e, A0, beta, P0, y0, slope, ref in _cases(kind):
        par = np.zeros(8)
        par[PAR_A], par[PAR_SLOPE], par[PAR_REF] = y0, slope, ref
        a_ref, u_ref, _, ok_ref = end_state(kind, side, A_e, u_e, ARTERY, A0, beta, P0, RHO,
                                            par, np.zeros(4), 0.0, 1e-4)
        for start in (A_e, 1.01 * a_ref, 0.97 * a_ref):
            a, u, ok = _artery_port_end(kind, side, A_e, u_e, start ** 0.25, A0, beta, P0, RHO,
                                        y0, slope, ref)
            if not ok_ref:
                continue
            assert ok, (A_e / A0, u_e, a_ref / A_e)
            assert abs(a - a_ref) <= 4e-15 * a_ref, (a, a_ref)
            c = math.sqrt(0.5 * beta * math.sqrt(a_ref) / RHO)   # the wave speed
            assert abs(u - u_ref) <= 1e-14 * (abs(u_ref) + c), (u, u_ref)
            solved += 1
    assert solved > 400


def test_a_start_where_newton_cannot_go_is_reported_not_answered():
    """No end state with the condition (a pressure that the outgoing characteristic cannot
    reach): not converged, and the caller then takes the general Newton, which reports it."""
    a, u, ok = _artery_port_end(END_PORT_P, 1.0, 5e-5, 0.2, 5e-5 ** 0.25, 5e-5, 1e7, 0.0, RHO,
                                -1e9, 0.0, 0.0)
    assert not ok and math.isnan(u)


def test_an_answer_far_from_the_start_is_left_to_the_general_newton():
    """A move of the end state far beyond a step's (here 8 kPa asked of a vessel at its
    reference pressure): the general Newton decides it (the root it finds from the edge
    state)."""
    par = np.zeros(8)
    A0 = 5e-5
    beta = 2.0 * RHO * 25.0 / math.sqrt(A0)       # c0 = 5 m/s
    par[PAR_A], par[PAR_SLOPE], par[PAR_REF] = 8e3, 1e8, 0.0
    a_ref, _, _, ok_ref = end_state(END_PORT_P, 1.0, A0, 0.3, ARTERY, A0, beta, 0.0, RHO, par,
                                    np.zeros(4), 0.0, 1e-4)
    assert ok_ref and a_ref > 1.1 * A0
    _, u, ok = _artery_port_end(END_PORT_P, 1.0, A0, 0.3, A0 ** 0.25, A0, beta, 0.0, RHO,
                                par[PAR_A], par[PAR_SLOPE], 0.0)
    assert not ok and math.isnan(u)


def _vein_cases(kind, n=200, seed=11):
    """Random vein ends (c0 0.8-4 m/s, alpha 0.6-1.4, slow flow) at a port with an affine
    condition near the response at the edge state."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        A0 = 10.0 ** rng.uniform(-5.0, -3.5)
        K = RHO * rng.uniform(0.8, 4.0) ** 2 / 11.5
        P0 = rng.uniform(0.0, 1.0e3)
        side = float(rng.choice((-1.0, 1.0)))
        A_e = A0 * rng.uniform(0.6, 1.4)
        u_e = side * rng.uniform(-0.1, 0.3)
        q = side * A_e * u_e
        p = pressure(VEIN, A_e, A0, K, P0)
        if kind == END_PORT_P:
            slope = 10.0 ** rng.uniform(5.5, 8.0)
            y0, ref = p + rng.uniform(-20.0, 20.0), q * rng.uniform(0.95, 1.05)
        else:
            slope = 10.0 ** rng.uniform(-9.0, -6.5)
            y0, ref = q * rng.uniform(0.95, 1.05), p + rng.uniform(-20.0, 20.0)
        yield side, A_e, u_e, A0, K, P0, y0, slope, ref


@pytest.mark.parametrize("kind", [END_PORT_P, END_PORT_Q])
def test_the_vein_port_newton_from_the_last_state_agrees_with_the_general_one(kind):
    solved = 0
    for side, A_e, u_e, A0, K, P0, y0, slope, ref in _vein_cases(kind):
        par = np.zeros(8)
        par[PAR_A], par[PAR_SLOPE], par[PAR_REF] = y0, slope, ref
        a_ref, u_ref, _, ok_ref = end_state(kind, side, A_e, u_e, VEIN, A0, K, P0, RHO, par,
                                            np.zeros(4), 0.0, 1e-4)
        if not ok_ref:
            continue
        for start in (a_ref, 1.02 * a_ref, 0.98 * a_ref):
            a, u, ok = _port_end_from(kind, side, A_e, u_e, start, VEIN, A0, K, P0, RHO, y0,
                                      slope, ref)
            assert ok, (A_e / A0, u_e, a_ref / A_e)
            assert abs(a - a_ref) <= 4e-15 * a_ref, (a, a_ref)
            c = math.sqrt(wave_speed2(VEIN, a_ref, A0, K, RHO))
            assert abs(u - u_ref) <= 1e-14 * (abs(u_ref) + c), (u, u_ref)
            solved += 1
    assert solved > 400


def test_a_negative_slope_is_left_to_the_general_newton():
    """With slope < 0 the condition need not be monotone on the subcritical branch: both port
    Newtons decline, whatever the start."""
    A0 = 5e-5
    beta = 2.0 * RHO * 25.0 / math.sqrt(A0)
    assert not _artery_port_end(END_PORT_P, 1.0, A0, 0.3, A0 ** 0.25, A0, beta, 0.0, RHO,
                                100.0, -1e6, 0.0)[2]
    assert not _port_end_from(END_PORT_Q, 1.0, A0, 0.1, A0, VEIN, A0, 500.0, 0.0, RHO, 0.0,
                              -1e-9, 0.0)[2]
