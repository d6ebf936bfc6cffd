"""Verification 7: the native resistance and RCR terminals."""

import math

import numpy as np
import pytest

from cosim.model.boundary_conditions import RCR, Flow, Resistance
from cosim.numerics import codes
from cosim.numerics.ends import commit_end, terminal_pressure
from cosim.physics.blood import Blood
from cosim.physics.tube_laws import pressure
from cosim.solve.solver import VesselSolver
from cosim.model.vessel import Vessel

BLOOD = Blood(rho=1060.0, mu=0.004)


def _vessel(length=0.15):
    return Vessel.artery("terminal", length, 1e-3, math.pi * 0.004**2, 8e6)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("outlet", ["resistance", "rcr"])
def test_steady_inflow_reaches_p_out_plus_q_r_total(order, outlet):
    Q0, P_out = 5e-6, 1000.0
    if outlet == "resistance":
        end, R_total = Resistance(1.5e9, P_out), 1.5e9
    else:
        end, R_total = RCR(2e8, 1.3e9, 1e-11, P_out), 1.5e9   # R_d C = 13 ms
    s = VesselSolver(_vessel(0.05), BLOOD, Flow(Q0), end, order=order)
    while s.t < 7.0:  # reflections between inlet and terminal decay by ~0.86 every 20 ms
        s.advance_chunk(2000)
    (al, ul), (ar, ur) = s.end_states()
    code, A0, K, P0 = s.law[0], s.A0, s.K, s.P0
    p_end = pressure(code, ar, A0[-1], K[-1], P0[-1])
    assert ar * ur == pytest.approx(Q0, rel=1e-8)
    assert p_end == pytest.approx(P_out + Q0 * R_total, rel=1e-8)
    # upstream, the steady momentum balance dA/dx (c^2 - u^2) = -K_f Q/A (friction drop)
    from scipy.integrate import solve_ivp
    from cosim.physics.tube_laws import wave_speed2
    rhs = lambda x, A: -BLOOD.K_f * Q0 / (A * (wave_speed2(code, A[0], A0[0], K[0], BLOOD.rho)  # noqa
                                              - Q0**2 / A**2))
    sol = solve_ivp(rhs, (s.vessel.length, 0.0), [ar], rtol=1e-12, atol=1e-20)
    p_in_exact = pressure(code, sol.y[0, -1], A0[0], K[0], P0[0])
    p_in = pressure(code, al, A0[0], K[0], P0[0])
    assert p_in - p_end == pytest.approx(p_in_exact - p_end, rel=1e-3)


def _rcr_alone(R_p, R_d, C, P_out, q_of_t, dt, n):
    """Drive the native RCR terminal alone with a flow held constant over each step."""
    par = RCR(R_p, R_d, C, P_out).parameters()
    st = RCR(R_p, R_d, C, P_out).initial_state()
    t, P = [], []
    for k in range(n):
        q = q_of_t(k * dt)
        commit_end(codes.END_RCR, 1.0, par, st, q, dt)
        t.append((k + 1) * dt)
        P.append(terminal_pressure(codes.END_RCR, par, st, q, 0.0, 0.0)[0])
    return np.array(t), np.array(P)


@pytest.mark.parametrize("R_p,C", [(1e8, 1e-9), (0.0, 1e-9), (1e3, 1e-12), (1e8, 1e-15)])
def test_rcr_step_response_is_analytic(R_p, C):
    """Step of inflow Q0 at t = 0 from P_C = P_out: P_in(t) = P_out + Q0 (R_p + R_d (1 - e^(-t/R_d C))),
    with steps of 1 ms and R_d C from 1 s down to 1e-6 s (stiff: an explicit Euler step, as in
    the paper's `eq:RCR_PC`, is unstable there)."""
    R_d, P_out, Q0 = 1e9, 500.0, 6e-6
    t, P = _rcr_alone(R_p, R_d, C, P_out, lambda t: Q0, 1e-3, 2000)
    exact = P_out + Q0 * (R_p + R_d * (1 - np.exp(-t / (R_d * C))))
    np.testing.assert_allclose(P, exact, rtol=1e-12)


def test_rcr_implicit_stage_pressure():
    """The second-stage pressure P_C(tau; q) + R_p q and its q-derivative (used by Newton)."""
    par = RCR(1e8, 1e9, 1e-9, 100.0).parameters()
    st = np.array([2000.0, 0, 0, 0])
    q, tau = 3e-6, 0.01
    p, dp = terminal_pressure(codes.END_RCR, par, st, q, tau, 0.0)
    e = math.exp(-tau / 1.0)
    assert p == pytest.approx(100 + q * 1e9 + (2000 - 100 - q * 1e9) * e + 1e8 * q, rel=1e-14)
    h = 1e-12
    fd = (terminal_pressure(codes.END_RCR, par, st, q + h, tau, 0.0)[0]
          - terminal_pressure(codes.END_RCR, par, st, q - h, tau, 0.0)[0]) / (2 * h)
    assert dp == pytest.approx(fd, rel=1e-6)


def test_coupled_rcr_conserves_volume_with_its_capacitor():
    """Vessel + RCR: the vessel's volume change equals the inflow minus what entered the RCR
    (the terminal's own balance is exact by its integrator, tested above)."""
    rcr = RCR(1e8, 1e9, 1e-10, 0.0)
    s = VesselSolver(_vessel(), BLOOD, Flow(lambda t: 1e-5 * np.sin(6 * t) ** 2), rcr, order=2)
    V0 = s.volume()
    s.advance(20000)
    c = s.counters()
    assert s.volume() - V0 == pytest.approx(c["volume_in_at_x0_m3"] - c["volume_out_at_L_m3"],
                                            abs=1e-15)
