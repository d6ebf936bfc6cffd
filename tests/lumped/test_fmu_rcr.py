"""Verification 2 (terminals): the RCR and resistance FMUs against their analytic solutions.

RCR, flow input (paper, 'Coupling an RCR circuit'):
    C dP_C/dt = Q_in - (P_C - P_out)/R_d,   P_in = P_C + R_p Q_in.
For Q_in constant on [t0, t]: P_C(t) = P_inf + (P_C(t0) - P_inf) exp(-(t - t0)/(R_d C)),
P_inf = P_out + R_d Q_in. The FMU integrator is exact for inputs held over a step, so the
FMU must match to round-off, whatever the stiffness.
"""
from __future__ import annotations

import numpy as np
import pytest

from cosim.fmi.instance import FMUInstance

VERSIONS = ("2.0", "3.0")
RTOL = 1e-8


def rcr_exact(t, q_of_t, R_p, R_d, C, P_out, P0, breaks=()):
    """P_in(t), P_C(t) for a piecewise-constant inflow switching at ``breaks``."""
    tau = R_d * C
    out_pc = np.empty_like(t)
    edges = [0.0, *breaks, np.inf]
    pc0, t0 = P0, 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        q = q_of_t(a)
        p_inf = P_out + R_d * q
        sel = (t >= a) & (t < b) if b < np.inf else (t >= a)
        out_pc[sel] = p_inf + (pc0 - p_inf) * np.exp(-(t[sel] - t0) / tau)
        if b < np.inf:
            pc0, t0 = p_inf + (pc0 - p_inf) * np.exp(-(b - t0) / tau), b
    q = np.array([q_of_t(s) for s in t])
    return out_pc + R_p * q, out_pc


def run_rcr(path, params, q_of_t, h, n):
    """Step the FMU n times with Q_in(t_k) held over [t_k, t_k + h]; outputs at t_k."""
    with FMUInstance(path, parameters=params, inputs={"Q_in": q_of_t(0.0)}) as fmu:
        t, p_in, p_c = [0.0], [fmu.get("P_in")[0]], [fmu.get("P_C")[0]]
        for k in range(n):
            fmu.step(h)
            tk = (k + 1) * h
            fmu.set({"Q_in": q_of_t(tk)})
            a, b = fmu.get("P_in", "P_C")
            t.append(tk), p_in.append(a), p_c.append(b)
    return np.array(t), np.array(p_in), np.array(p_c)


PHYSIO = dict(R_p=1.2e7, R_d=1.08e8, C=1.0e-8, P_out=600.0, P_C_0=2000.0)


@pytest.mark.parametrize("version", VERSIONS)
def test_rcr_constant_inflow(fmu_path, version):
    q = lambda t: 5.0e-6  # noqa: E731
    t, p_in, p_c = run_rcr(fmu_path("Cosim.Terminals.RCR", version), PHYSIO, q, 1e-3, 3000)
    e_in, e_c = rcr_exact(t, q, **{k: PHYSIO[k] for k in ("R_p", "R_d", "C", "P_out")},
                          P0=PHYSIO["P_C_0"])
    np.testing.assert_allclose(p_c, e_c, rtol=RTOL, atol=0)
    np.testing.assert_allclose(p_in, e_in, rtol=RTOL, atol=0)
    assert p_in[-1] == pytest.approx(1200.0 + (2000.0 - 1140.0) * np.exp(-3.0 / 1.08), rel=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_rcr_step_inflow(fmu_path, version):
    t_s = 0.25
    q = lambda t: 8.0e-6 if t < t_s - 1e-12 else 1.0e-6  # noqa: E731
    t, p_in, p_c = run_rcr(fmu_path("Cosim.Terminals.RCR", version), PHYSIO, q, 1e-3, 1000)
    e_in, e_c = rcr_exact(t, lambda s: 8e-6 if s < t_s - 1e-12 else 1e-6,
                          **{k: PHYSIO[k] for k in ("R_p", "R_d", "C", "P_out")},
                          P0=PHYSIO["P_C_0"], breaks=(t_s,))
    np.testing.assert_allclose(p_c, e_c, rtol=RTOL, atol=0)
    np.testing.assert_allclose(p_in, e_in, rtol=RTOL, atol=0)
    # the proximal jump R_p (Q2 - Q1) appears at once
    k = int(round(t_s / 1e-3))
    assert p_in[k] - p_in[k - 1] == pytest.approx(1.2e7 * (1e-6 - 8e-6) + (p_c[k] - p_c[k - 1]),
                                                  rel=1e-9)


@pytest.mark.parametrize("version", VERSIONS)
def test_stiff_rcr_right_answer_with_large_step(fmu_path, version):
    """R_p C = 1e-6 s (R_d C = 9e-6 s) stepped with h = 1e-3 s: still the exact solution
    (explicit Euler, the paper's eq:RCR_PC, has amplification 1 - h/(R_d C) = -110)."""
    params = dict(R_p=1.0e6, R_d=9.0e6, C=1.0e-12, P_out=0.0, P_C_0=500.0)
    q = lambda t: 2.0e-6 * (1.0 + np.sin(2 * np.pi * t))  # noqa: E731 (held over each step)
    h, n = 1e-3, 400
    t, p_in, p_c = run_rcr(fmu_path("Cosim.Terminals.RCR", version), params, q, h, n)
    # exact solution of the sampled-and-held inflow, step by step
    tau = params["R_d"] * params["C"]
    pc = [params["P_C_0"]]
    for k in range(n):
        p_inf = params["R_d"] * q(k * h)
        pc.append(p_inf + (pc[-1] - p_inf) * np.exp(-h / tau))
    np.testing.assert_allclose(p_c, pc, rtol=RTOL, atol=0)
    assert np.all(np.isfinite(p_in))
    assert 1.0 - h / tau == pytest.approx(-110.11, abs=0.01)


@pytest.mark.parametrize("version", VERSIONS)
def test_variable_communication_steps(fmu_path, version):
    """Steps of different sizes give the same states as the analytic solution."""
    q = lambda t: 3.0e-6  # noqa: E731
    sizes = [1e-4, 3e-3, 1e-2, 7e-4, 0.05, 2e-5, 0.2]
    with FMUInstance(fmu_path("Cosim.Terminals.RCR", version), parameters=PHYSIO,
                     inputs={"Q_in": 3.0e-6}) as fmu:
        t = 0.0
        for h in sizes:
            fmu.step(h)
            t += h
            _, e_c = rcr_exact(np.array([t]), q, **{k: PHYSIO[k] for k in ("R_p", "R_d", "C", "P_out")},
                               P0=PHYSIO["P_C_0"])
            assert fmu.get("P_C")[0] == pytest.approx(e_c[0], rel=RTOL)


@pytest.mark.parametrize("version", VERSIONS)
def test_rcr_pressure_input(fmu_path, version):
    """Pressure in, flow out: with P_in constant, P_C relaxes with tau = C R_p R_d/(R_p + R_d)
    to P_inf = (R_d P_in + R_p P_out)/(R_p + R_d); Q_in = (P_in - P_C)/R_p."""
    R_p, R_d, C, P_out, P0, P_in = 1.2e7, 1.08e8, 1.0e-8, 600.0, 0.0, 13000.0
    tau = C * R_p * R_d / (R_p + R_d)
    p_inf = (R_d * P_in + R_p * P_out) / (R_p + R_d)
    with FMUInstance(fmu_path("Cosim.Terminals.RCRPressureInput", version),
                     parameters=dict(R_p=R_p, R_d=R_d, C=C, P_out=P_out, P_C_0=P0),
                     inputs={"P_in": P_in}) as fmu:
        for k in range(1, 501):
            fmu.step(1e-3)
            pc_exact = p_inf + (P0 - p_inf) * np.exp(-k * 1e-3 / tau)
            pc, q = fmu.get("P_C", "Q_in")
            assert pc == pytest.approx(pc_exact, rel=RTOL)
            assert q == pytest.approx((P_in - pc_exact) / R_p, rel=RTOL)


@pytest.mark.parametrize("version", VERSIONS)
def test_resistance(fmu_path, version):
    with FMUInstance(fmu_path("Cosim.Terminals.Resistance", version),
                     parameters={"R": 2.0e8, "P_out": 300.0}, inputs={"Q_in": 4e-6}) as fmu:
        assert fmu.get("P_in")[0] == pytest.approx(300.0 + 2.0e8 * 4e-6, rel=1e-15)
        fmu.step(1e-3)
        fmu.set({"Q_in": -1e-6})
        assert fmu.get("P_in")[0] == pytest.approx(300.0 - 2.0e8 * 1e-6, rel=1e-15)
        assert fmu.directional(["P_in"], ["Q_in"], [1.0])[0] == pytest.approx(2.0e8, rel=1e-15)


@pytest.mark.parametrize("version", VERSIONS)
def test_rcr_directional_derivatives(fmu_path, version):
    """dP_in/dQ_in = R_p (the master's interface Newton), d(der P_C)/dP_C = -1/(R_d C)."""
    with FMUInstance(fmu_path("Cosim.Terminals.RCR", version), parameters=PHYSIO,
                     inputs={"Q_in": 1e-6}) as fmu:
        fmu.step(1e-3)
        assert fmu.directional(["P_in"], ["Q_in"], [1.0])[0] == pytest.approx(1.2e7, rel=1e-15)
        assert fmu.directional(["der(P_C)"], ["P_C"], [1.0])[0] == pytest.approx(
            -1.0 / (1.08e8 * 1e-8), rel=1e-14)
        # seeds combine linearly: d(P_in) = dP_C + R_p dQ_in
        assert fmu.directional(["P_in"], ["P_C", "Q_in"], [2.0, 3.0])[0] == pytest.approx(
            2.0 + 3.0 * 1.2e7, rel=1e-15)
        # with respect to a parameter: dP_in/dR_p = Q_in
        assert fmu.directional(["P_in"], ["R_p"], [1.0])[0] == pytest.approx(1e-6, rel=1e-15)
