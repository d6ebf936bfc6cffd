"""Verification 2-5: linear pulse (Boileau benchmark 1), an exact nonlinear solution, mass
conservation, and the observed order of convergence."""

import math

import numpy as np
import pytest

from cosim.model.boundary_conditions import RCR, Area, Closed, Flow, NonReflecting, Periodic
from cosim.physics.blood import Blood
from cosim.solve.solver import VesselSolver
from cosim.model.vessel import Vessel

from helpers import INVISCID, boileau_pulse_artery_params, l1


# -- 2. linear pulse ------------------------------------------------------------------------------
@pytest.mark.parametrize("order,dx", [(2, 2e-3), (1, 5e-4)])
def test_linear_pulse_speed_and_amplitude(order, dx):
    """Q_in = 1e-6 exp(-1e4 (t - 0.05)^2), non-reflecting outlet. Arrival times (centroid of the
    pressure pulse) at L/4, L/2, 3L/4 give c0 within 1 %; the peak pressure is rho c0 Q / A0
    within 2 % (second order; the first-order scheme smears the peak, so for it only the speed
    is asserted)."""
    A0, beta, c0 = boileau_pulse_artery_params()
    L = 2.0
    v = Vessel.artery("pulse", L, dx, A0, beta)
    s = VesselSolver(v, INVISCID, Flow(lambda t: 1e-6 * np.exp(-1e4 * (t - 0.05) ** 2)),
                     NonReflecting(), order=order, limiter="mc")
    xs = np.array([L / 4, L / 2, 3 * L / 4])
    t, P = [], []
    while s.t < 0.42:
        s.advance_chunk(4)
        t.append(s.t)
        P.append(s.sample_at(xs)[3])
    t, P = np.array(t), np.array(P)
    arrival = (t[:, None] * P).sum(0) / P.sum(0)
    speeds = np.diff(xs) / np.diff(arrival)
    assert np.all(np.abs(speeds / c0 - 1) < 0.01), speeds / c0
    if order == 2:
        P_lin = INVISCID.rho * c0 * 1e-6 / A0
        assert np.all(np.abs(P.max(0) / P_lin - 1) < 0.02), P.max(0) / P_lin


# -- 3. exact nonlinear solution -------------------------------------------------------------------
def _exact(C1, C2, C3):
    return (lambda x, t: np.full_like(x, C2 / (C1 + t)),
            lambda x, t: C2 * (C3 + x) / (C1 + t) ** 2)


def _run_exact(v, order, n_steps, t_end, C):
    A_ex, Q_ex = _exact(*C)
    C1, C2, C3 = C
    s = VesselSolver(v, INVISCID, Flow(lambda t: C2 * C3 / (C1 + t) ** 2),
                     Area(lambda t: C2 / (C1 + t) + 0 * t), order=order, limiter="mc",
                     dt=t_end / n_steps, initial_pressure=v.law.pressure(A_ex(v.x, 0.0)),
                     initial_flow=Q_ex(v.x, 0.0))
    s.advance(n_steps)
    return s, A_ex(v.x, t_end), Q_ex(v.x, t_end)


@pytest.mark.parametrize("law", ["artery", "vein"])
def test_exact_nonlinear_solution(law):
    """A = C2/(C1 + t), u = (C3 + x)/(C1 + t) solves the inviscid equations for any tube law
    with uniform parameters (Delestre & Lagree 2013). Errors after 0.2 s are below 1e-4
    (relative, L1) for the second-order scheme and shrink at the scheme's order."""
    L = 0.2
    if law == "artery":
        A0 = 3e-4
        make = lambda n: Vessel.artery("exact", L, L / n, A0, 2e6)  # noqa
    else:
        A0 = 2e-4
        make = lambda n: Vessel.vein("exact", L, L / n, A0, 200.0)  # noqa
    C = (1.0, 1.2 * A0, 0.05)
    errs = {}
    for order in (1, 2):
        for n in (25, 50, 100):
            s, A, Q = _run_exact(make(n), order, 40 * n, 0.2, C)
            errs[order, n] = (l1(s.A, A) / A.mean(), l1(s.Q, Q) / np.abs(Q).mean())
    assert errs[2, 100][0] < 1e-4 and errs[2, 100][1] < 1e-3, errs
    for order in (1, 2):
        q = errs[order, 50][1] / errs[order, 100][1]
        assert math.log2(q) > 0.8 * order, (order, errs)


# -- 4. mass ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("ends", ["closed", "periodic"])
def test_volume_conserved_with_closed_or_periodic_ends(order, ends):
    A0, beta, _ = boileau_pulse_artery_params()
    v = Vessel.artery("box", 0.5, 2e-3, lambda x: A0 * (1 + 0.3 * (x > 0.3)), beta)
    end = Closed() if ends == "closed" else Periodic()
    s = VesselSolver(v, Blood(), end, Closed() if ends == "closed" else Periodic(), order=order,
                     initial_pressure=1e4 + 2e3 * np.exp(-((v.x - 0.2) / 0.03) ** 2))
    V0 = s.volume()
    s.advance(3000)
    assert abs(s.volume() - V0) <= 1e-14 * V0
    assert np.max(np.abs(s.Q)) > 1e-7  # something did move


@pytest.mark.parametrize("order", [1, 2])
def test_volume_change_equals_boundary_flux(order):
    A0, beta, _ = boileau_pulse_artery_params()
    v = Vessel.artery("open", 0.3, 1e-3, A0, beta)
    s = VesselSolver(v, Blood(), Flow(lambda t: 5e-5 * np.sin(8 * t) ** 2), RCR(5e6, 1e8, 1e-8),
                     order=order)
    V0 = s.volume()
    s.advance(5000)
    c = s.counters()
    assert s.volume() - V0 == pytest.approx(c["volume_in_at_x0_m3"] - c["volume_out_at_L_m3"],
                                            abs=1e-14 * V0)
    # and the inlet's integrated flux is the prescribed flow's integral (Q imposed exactly)
    t = np.linspace(0, s.t, 200001)
    assert c["volume_in_at_x0_m3"] == pytest.approx(np.trapezoid(5e-5 * np.sin(8 * t) ** 2, t),
                                                    rel=2e-3 if order == 1 else 1e-6)


# -- 5. observed order on a smooth periodic problem -------------------------------------------------
def _smooth_wave(n, order, limiter="mc", law="artery"):
    L = 1.0
    if law == "artery":
        A0, beta, c0 = boileau_pulse_artery_params()
        v = Vessel.artery("smooth", L, L / n, A0, beta)
    else:
        A0, c0 = 2e-4, math.sqrt(11.5 * 100.0 / INVISCID.rho)
        v = Vessel.vein("smooth", L, L / n, A0, 100.0)
    t_end = 0.3 * L / c0
    s = VesselSolver(v, INVISCID, Periodic(), Periodic(), order=order, limiter=limiter,
                     dt=t_end / (4 * n))
    # cell averages of A0 (1 + 0.1 sin(2 pi x)): exact for the initial state
    xl, xr = v.x - v.dx / 2, v.x + v.dx / 2
    s.A[:] = A0 * (1 + 0.1 * (np.cos(2 * np.pi * xl) - np.cos(2 * np.pi * xr)) / (2 * np.pi * v.dx))
    s.advance(4 * n)
    return s.A.copy(), s.Q.copy()


def _restrict(a, factor):
    return a.reshape(-1, factor).mean(axis=1)


@pytest.mark.parametrize("law", ["artery", "vein"])
def test_observed_order_of_convergence(law):
    """Self-convergence against a fine-grid solution: log2 of successive error ratios is about 1
    for the first-order scheme and about 2 for the second-order one."""
    grids = [50, 100, 200]
    for order, lo, hi in ((1, 0.8, 1.3), (2, 1.8, 2.4)):
        ref_A, _ = _smooth_wave(1600, order, law=law)
        errs = [l1(_smooth_wave(n, order, law=law)[0], _restrict(ref_A, 1600 // n)) for n in grids]
        orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
        assert np.all((orders > lo) & (orders < hi)), (order, orders, errs)
