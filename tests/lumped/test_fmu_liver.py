"""Verification 2 and 4 (liver): closed form of ERRATA item 10, mass balance at steady
state, FMI 2.0 = FMI 3.0, and the resected lobe.

Each lobe obeys (eq:liver_system_1..4 with ERRATA item 9)
    C_l M dP_t,i/dt = P_a/R_ha + P_pv/R_pv + P_v/R_l - P_t,i (1/R_ha + 1/R_pv + 1/R_l),
so with constant pressures (ERRATA item 10)
    P_t,i(t) = (P_t,i(0) + C_1/C_2) exp(C_2 t) - C_1/C_2,
    C_1 = (P_a/R_ha + P_pv/R_pv + P_v/R_l)/(C_l M),  C_2 = -(1/R_ha + 1/R_pv + 1/R_l)/(C_l M),
and Q_a,i = (M_i/M)(P_a - P_t,i)/R_ha, Q_pv,i = (M_i/M)(P_pv - P_t,i)/R_pv,
Q_v,i = (M_i/M)(P_t,i - P_v)/R_l.
"""
from __future__ import annotations

import numpy as np
import pytest

from cosim.fmi.instance import FMUInstance

LIVER = "Cosim.Organs.Liver"
VERSIONS = ("2.0", "3.0")
RTOL = 1e-8
LOBES = (1, 2, 3)

# a liver with a time constant C_l M / G of 0.15 s and distinct initial lobe pressures
PARAMS = dict(R_ha=1.8304e9, R_pv=2.3466666666666668e7, R_l=4.4e6, C_l=2.7e-8, M=1.5,
              M_1=0.9, M_2=0.45, M_3=0.15, P_t_1_0=0.0, P_t_2_0=560.0, P_t_3_0=2000.0)
PRESSURES = dict(P_a=12500.0, P_pv=1100.0, P_v=400.0)

OUTPUTS = ([f"P_t_{i}" for i in LOBES] + [f"Q_{k}_{i}" for k in ("a", "pv", "v") for i in LOBES]
           + ["Q_a", "Q_pv", "Q_v"])


def closed_form(t, p, u):
    """Lobe pressures and flows of ERRATA item 10 (arrays over t)."""
    g = 1 / p["R_ha"] + 1 / p["R_pv"] + 1 / p["R_l"]
    c1 = (u["P_a"] / p["R_ha"] + u["P_pv"] / p["R_pv"] + u["P_v"] / p["R_l"]) / (p["C_l"] * p["M"])
    c2 = -g / (p["C_l"] * p["M"])
    out = {}
    for i in LOBES:
        pt = (p[f"P_t_{i}_0"] + c1 / c2) * np.exp(c2 * t) - c1 / c2
        w = p[f"M_{i}"] / p["M"]
        out[f"P_t_{i}"] = pt
        out[f"Q_a_{i}"] = w * (u["P_a"] - pt) / p["R_ha"]
        out[f"Q_pv_{i}"] = w * (u["P_pv"] - pt) / p["R_pv"]
        out[f"Q_v_{i}"] = w * (pt - u["P_v"]) / p["R_l"]
    for k in ("a", "pv", "v"):
        out[f"Q_{k}"] = sum(out[f"Q_{k}_{i}"] for i in LOBES)
    return out


def run(path, params, pressures, h, n):
    with FMUInstance(path, parameters=params, inputs=pressures) as fmu:
        rows = [fmu.get(*OUTPUTS)]
        for _ in range(n):
            fmu.step(h)
            rows.append(fmu.get(*OUTPUTS))
    return np.arange(n + 1) * h, {name: col for name, col in zip(OUTPUTS, np.array(rows).T)}


@pytest.mark.parametrize("version", VERSIONS)
def test_liver_matches_closed_form(fmu_path, version):
    t, res = run(fmu_path(LIVER, version), PARAMS, PRESSURES, 1e-3, 1000)
    exact = closed_form(t, PARAMS, PRESSURES)
    for name in OUTPUTS:
        scale = np.max(np.abs(exact[name]))
        # relative to the signal's magnitude (flows of a lobe cross zero during the transient)
        np.testing.assert_allclose(res[name], exact[name], rtol=RTOL, atol=RTOL * scale,
                                   err_msg=name)
    # and pointwise relative where the value is away from zero
    np.testing.assert_allclose(res["P_t_3"], exact["P_t_3"], rtol=RTOL, atol=0)


@pytest.mark.parametrize("version", VERSIONS)
def test_liver_mass_balance_at_steady_state(fmu_path, version):
    """Q_v = Q_a + Q_pv once dP_t/dt = 0 (the paper's 'inflow equals outflow')."""
    with FMUInstance(fmu_path(LIVER, version), parameters=PARAMS, inputs=PRESSURES) as fmu:
        for _ in range(10):
            fmu.step(1.0)  # 10 s = 66 time constants
        qa, qpv, qv = fmu.get("Q_a", "Q_pv", "Q_v")
        d = fmu.get(*[f"der(P_t_{i})" for i in LOBES])
    assert abs(qv - (qa + qpv)) <= 4 * np.finfo(float).eps * qv
    # the steady lobe pressure is C_1/C_2-free: P_t = (P_a/R_ha + P_pv/R_pv + P_v/R_l)/G
    assert np.all(np.abs(d) < 1e-9)


@pytest.mark.parametrize("version", VERSIONS)
def test_liver_lobes_split_flow_by_mass(fmu_path, version):
    p = dict(PARAMS, P_t_1_0=700.0, P_t_2_0=700.0, P_t_3_0=700.0)
    with FMUInstance(fmu_path(LIVER, version), parameters=p, inputs=PRESSURES) as fmu:
        fmu.step(0.05)
        q = fmu.get("Q_a_1", "Q_a_2", "Q_a_3", "Q_a")
    np.testing.assert_allclose(q[:3] / q[3], [0.6, 0.3, 0.1], rtol=1e-14)


def test_fmi2_and_fmi3_give_the_same_results(fmu_path):
    """Same C implementation behind both interfaces: identical numbers, bit for bit."""
    pressures = [dict(P_a=12000.0 + 3000 * np.sin(2 * np.pi * k / 50), P_pv=1000.0, P_v=450.0)
                 for k in range(200)]
    results = {}
    for version in VERSIONS:
        with FMUInstance(fmu_path(LIVER, version), parameters=PARAMS,
                         inputs=pressures[0]) as fmu:
            rows = []
            for u in pressures:
                fmu.set(u)
                fmu.step(2e-3)
                rows.append(fmu.get(*OUTPUTS))
        results[version] = np.array(rows)
    np.testing.assert_array_equal(results["2.0"], results["3.0"])


@pytest.mark.parametrize("version", VERSIONS)
def test_resected_lobe(fmu_path, version):
    """M_3 = 0: no flow through lobe 3, and the liver behaves as a liver of mass M - M_3.

    Reference: a liver of mass M' = M_1 + M_2 whose lobe 2 is split into two lobes of
    M_2/2 (same parameters otherwise). The resected liver's totals and lobe 1 must equal the
    reference's, and its lobe 2 must equal the reference's lobes 2 + 3.
    """
    m1, m2 = PARAMS["M_1"], PARAMS["M_2"]
    common = dict(PARAMS, M=m1 + m2, P_t_1_0=300.0, P_t_2_0=300.0, P_t_3_0=300.0)
    resected = dict(common, M_1=m1, M_2=m2, M_3=0.0)
    reference = dict(common, M_1=m1, M_2=m2 / 2, M_3=m2 / 2)
    _, a = run(fmu_path(LIVER, version), resected, PRESSURES, 1e-3, 300)
    _, b = run(fmu_path(LIVER, version), reference, PRESSURES, 1e-3, 300)
    for k in ("a", "pv", "v"):
        assert np.all(a[f"Q_{k}_3"] == 0.0)
        np.testing.assert_allclose(a[f"Q_{k}"], b[f"Q_{k}"], rtol=1e-13, atol=0)
        np.testing.assert_allclose(a[f"Q_{k}_1"], b[f"Q_{k}_1"], rtol=1e-13, atol=0)
        np.testing.assert_allclose(a[f"Q_{k}_2"], b[f"Q_{k}_2"] + b[f"Q_{k}_3"], rtol=1e-13,
                                   atol=0)
    # and the whole liver still matches the closed form with M = M_1 + M_2
    exact = closed_form(np.arange(301) * 1e-3, resected, PRESSURES)
    np.testing.assert_allclose(a["Q_v"], exact["Q_v"], rtol=RTOL, atol=0)


@pytest.mark.parametrize("version", VERSIONS)
def test_liver_directional_derivatives(fmu_path, version):
    """dQ_a/dP_a = 1/R_ha and dQ_v/dP_t,1 = (M_1/M)/R_l."""
    with FMUInstance(fmu_path(LIVER, version), parameters=PARAMS, inputs=PRESSURES) as fmu:
        fmu.step(1e-3)
        assert fmu.directional(["Q_a"], ["P_a"], [1.0])[0] == pytest.approx(
            1 / PARAMS["R_ha"], rel=1e-14)
        assert fmu.directional(["Q_v"], ["P_t_1"], [1.0])[0] == pytest.approx(
            0.6 / PARAMS["R_l"], rel=1e-14)
        g = 1 / PARAMS["R_ha"] + 1 / PARAMS["R_pv"] + 1 / PARAMS["R_l"]
        assert fmu.directional(["der(P_t_2)"], ["P_t_2"], [1.0])[0] == pytest.approx(
            -g / (PARAMS["C_l"] * PARAMS["M"]), rel=1e-14)
