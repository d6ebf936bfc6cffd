"""Cosim.Organs.Heart: the double-Hill elastances (Mynard et al. 2012) and the FMU's integrator
on this nonlinear model whose time dependence is the phase state phi (der(phi) = 1/T_cycle)."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cosim.lumped.closed_loop import MMHG, double_hill_max, load
from cosim.fmi.instance import FMUInstance

HEART = "Cosim.Organs.Heart"


@pytest.fixture(scope="module")
def heart():
    return load(HEART)


def _p(model, **values):
    return np.array([values.get(v.name, v.start) for v in model.parameters], dtype=float)


def test_activation_normalisation(heart):
    """a_max_v, a_max_a are the maxima of the double-Hill products for the default shape."""
    d = {v.name: v.start for v in heart.parameters}
    for s in ("v", "a"):
        assert d[f"a_max_{s}"] == pytest.approx(double_hill_max(
            d[f"m_1_{s}"], d[f"m_2_{s}"], d[f"tau_1_{s}"], d[f"tau_2_{s}"], d["T_cycle"]), rel=1e-12)


def test_elastance_over_a_cycle(heart):
    """E(t) = E_min + (E_max - E_min) a(t) with max a = 1, E(0) = E_min, periodic in phi,
    and the atria contracting at t_onset_a."""
    d = {v.name: v.start for v in heart.parameters}
    g = ca.Function("g", [heart.x, heart.u, heart.p], [heart.out])
    names = [v.name for v in heart.outputs]
    x0 = np.array(ca.Function("x0", [heart.p], [heart.x0])(_p(heart))).ravel()
    phis = np.linspace(0.0, 2.0, 4001)[:-1]
    e = {n: [] for n in ("E_lv", "E_la")}
    for phi in phis:
        x = x0.copy()
        x[0] = phi
        y = dict(zip(names, np.array(g(x, [1e4, 500.0], _p(heart))).ravel()))
        for n in e:
            e[n].append(y[n])
    e_lv, e_la = np.array(e["E_lv"]), np.array(e["E_la"])
    assert e_lv.max() == pytest.approx(d["E_max_lv"], rel=1e-5)
    assert e_lv[0] == pytest.approx(d["E_min_lv"], rel=1e-12)
    np.testing.assert_allclose(e_lv[:2000], e_lv[2000:], rtol=1e-12)
    # left-ventricular peak about 0.31 s after the onset (systole), atrial peak 0.11 s after its onset
    t = phis[:2000] * d["T_cycle"]
    assert t[np.argmax(e_lv[:2000])] == pytest.approx(0.3127, abs=1e-3)
    t_peak_a = t[np.argmax(e_la[:2000])]
    assert t_peak_a == pytest.approx(d["t_onset_a"] + 0.1134, abs=1e-3)
    # diastolic elastance is the passive one away from the contractions
    assert e_lv[int(0.7 / 0.8 * 2000)] == pytest.approx(d["E_min_lv"], rel=1e-3)


def test_valves_are_diodes(heart):
    """Forward flow dP/R at a large forward drop; at a large reverse drop only the smoothing's
    tiny forward leak dP_valve^2/(4 R |dP|), never backflow; and the flow rises monotonically
    with the drop (no negative conductance near closure, which made the coupled aortic root
    lose its end state)."""
    d = {v.name: v.start for v in heart.parameters}
    g = ca.Function("g", [heart.x, heart.u, heart.p], [heart.out])
    names = [v.name for v in heart.outputs]
    x0 = np.array(ca.Function("x0", [heart.p], [heart.x0])(_p(heart))).ravel()
    y = dict(zip(names, np.array(g(x0, [1e4, 500.0], _p(heart))).ravel()))
    dp = y["P_lv"] - 1e4  # closed aortic valve in diastole
    w, r = d["dP_valve"], d["R_av"]
    assert dp < -50 * MMHG and 0 <= y["Q_ao"] <= 1.001 * w * w / (4 * r * abs(dp))
    big = dict(zip(names, np.array(g(x0, [y["P_lv"] - 20 * MMHG, 500.0], _p(heart))).ravel()))
    assert big["Q_ao"] == pytest.approx(20 * MMHG / r, rel=1e-3)
    drops = np.linspace(-30 * MMHG, 30 * MMHG, 601)
    flows = np.array([float(dict(zip(names, np.array(g(x0, [y["P_lv"] - s, 500.0],
                                                        _p(heart))).ravel()))["Q_ao"])
                      for s in drops])
    assert np.all(flows >= 0) and np.all(np.diff(flows) > 0)


def test_fmu_integrator_order_on_the_heart(fmu_path):
    """The FMU's exponential Rosenbrock-Euler step on the nonlinear heart (inputs held): the
    error after one cycle against CVODES (rtol 1e-12) falls at least as h^2 (measured 2.35)."""
    heart = load(HEART)
    u = [11000.0, 600.0]
    p = heart.default_parameters()
    x0 = np.array(ca.Function("x0", [heart.p], [heart.x0])(p)).ravel()
    period = 0.8
    ode = ca.substitute(heart.ode, ca.vertcat(heart.u, heart.p), ca.DM(u + list(p)))
    ref = ca.integrator("ref", "cvodes", {"x": heart.x, "ode": ode}, 0.0, period,
                        {"reltol": 1e-12, "abstol": 1e-14, "max_num_steps": 10 ** 7})
    x_ref = np.array(ref(x0=x0)["xf"]).ravel()
    names = [v.name for v in heart.states]
    scale = np.array([abs(v.nominal) if v.nominal else 1e3 for v in heart.states])
    scale[0] = 1.0
    errors = []
    hs = [4e-4, 2e-4, 1e-4]
    for h in hs:
        with FMUInstance(fmu_path(HEART, "3.0"), inputs={"P_ao": u[0], "P_vc": u[1]}) as f:
            for _ in range(int(round(period / h))):
                f.step(h)
            x = f.get(*names)
        errors.append(np.max(np.abs(x - x_ref) / scale))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.9), (errors, orders)
    assert errors[-1] < 2e-6, errors  # relative to 100 ml and 1 kPa, after a whole cycle
