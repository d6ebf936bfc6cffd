"""Cosim.Organs.LiverPortalFlow (portal flow in, portal pressure out) against Cosim.Organs.Liver
(portal pressure in): with the buffer response and recruitment off they are the same model.

The old liver is driven by a prescribed portal pressure P_pv(t); its portal inflow Q_pv(t) drives
the new one. Both are integrated side by side with the same fixed-step RK4 on the models'
equations (the CasADi functions compiled into the FMUs), so any difference is round-off.
The regulated options are checked against their formulas."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.lumped.closed_loop import load

OLD, NEW = "Cosim.Organs.Liver", "Cosim.Organs.LiverPortalFlow"


def _functions(class_name):
    m = load(class_name)
    f = m.functions()
    return m, f["cm_ode"], f["cm_out"]


def _params(model, values):
    return np.array([values.get(v.name, v.start) for v in model.parameters], dtype=float)


def _outputs(model, y, x):
    names = [v.name for v in model.outputs]
    d = dict(zip(names, np.array(y).ravel()))
    d.update({v.name: x[i] for i, v in enumerate(model.states)})
    return d


@pytest.mark.parametrize("masses", [(0.9, 0.45, 0.15), (0.0, 0.45, 0.15), (0.0, 0.0, 0.15)])
def test_reproduces_the_pressure_driven_liver(masses):
    old, f_old, g_old = _functions(OLD)
    new, f_new, g_new = _functions(NEW)
    common = {"M_1": masses[0], "M_2": masses[1], "M_3": masses[2], "M": sum(masses),
              "P_t_1_0": 560.0, "P_t_2_0": 700.0, "P_t_3_0": 400.0}
    p_old, p_new = _params(old, common), _params(new, common)
    assert dict(zip([v.name for v in new.parameters], p_new))["k_habr"] == 0.0
    assert dict(zip([v.name for v in new.parameters], p_new))["alpha_rec"] == 0.0
    assert dict(zip([v.name for v in new.parameters], p_new))["k_sat"] == 0.0
    assert dict(zip([v.name for v in new.parameters], p_new))["law_rec"] == 2.0

    def p_a(t):
        return 12000.0 + 3000.0 * np.sin(2 * np.pi * t / 0.8)

    def p_pv(t):  # a portal pressure with a pulse and a slow drift
        return 1000.0 + 150.0 * np.sin(2 * np.pi * t / 0.8 + 0.3) + 200.0 * t

    p_v = 450.0

    def rhs(t, x_old, x_new):
        u_old = [p_a(t), p_pv(t), p_v]
        y_old = _outputs(old, g_old(x_old, u_old, p_old), x_old)
        u_new = [p_a(t), y_old["Q_pv"], p_v]
        y_new = _outputs(new, g_new(x_new, u_new, p_new), x_new)
        return (np.array(f_old(x_old, u_old, p_old)).ravel(),
                np.array(f_new(x_new, u_new, p_new)).ravel(), y_old, y_new)

    x_old = np.array([560.0, 700.0, 400.0])
    # the new liver's states: the lobe pressures, the filtered pressures of the recruitment
    # (P_rec of law 1, the distending pressures P_d of law 2; no effect with alpha_rec = 0),
    # the volumes through its pressure ports
    assert [v.name for v in new.states] == ["P_t_1", "P_t_2", "P_t_3", "P_rec", "P_d_1",
                                            "P_d_2", "P_d_3", "V_port_a", "V_port_v"]
    x_new = np.concatenate([x_old, [1040.0, 900.0, 500.0, 300.0], np.zeros(2)])
    h, worst = 2e-3, 0.0
    for k in range(1000):  # 2 s, RK4
        t = k * h
        a1, b1, y_old, y_new = rhs(t, x_old, x_new)
        a2, b2, *_ = rhs(t + h / 2, x_old + h / 2 * a1, x_new + h / 2 * b1)
        a3, b3, *_ = rhs(t + h / 2, x_old + h / 2 * a2, x_new + h / 2 * b2)
        a4, b4, *_ = rhs(t + h, x_old + h * a3, x_new + h * b3)
        # the compared quantities at t: lobe pressures and flows, totals, P_pv
        assert y_new["P_pv"] == pytest.approx(p_pv(t), rel=1e-13, abs=1e-10)
        for name in ["P_t_1", "P_t_2", "P_t_3", "Q_a", "Q_v"] + [
                f"Q_{w}_{i}" for w in ("a", "pv", "v") for i in (1, 2, 3)]:
            scale = 1e3 if name.startswith("P") else 1e-5
            worst = max(worst, abs(y_new[name] - y_old[name]) / scale)
        x_old = x_old + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        x_new = x_new + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
    assert worst < 1e-12, worst  # round-off of the scale (1 kPa, 10 ml/s)
    # the liver is not at rest: the comparison covered a transient
    assert abs(x_old[0] - 560.0) > 10.0


def test_regulation_formulas():
    """HABR factor h = 2/(1 + exp(k (q - q_ref)/q_ref)), recruitment c = (1 + a (P_t - P_ref))^4,
    and the volume balance C_l M_i dP_t,i/dt = Q_a,i + Q_pv,i - Q_v,i with both on."""
    new, f_new, g_new = _functions(NEW)
    values = {"k_habr": 1.8, "law_rec": 1, "alpha_rec": 1.5e-4, "P_t_ref": 560.0,
              "q_pv_ref": 1.25e-5}
    p = _params(new, values)
    pd = dict(zip([v.name for v in new.parameters], p))
    assert pd["k_sat"] == 0.0 and pd["beta_rec"] == 0.0    # Linehan's law of P_t, no ceiling
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = np.concatenate([rng.uniform(300.0, 1500.0, 3), [rng.uniform(500.0, 3000.0)],
                            rng.uniform(300.0, 1500.0, 3), rng.uniform(0.0, 1e-3, 2)])
        u = [rng.uniform(8000, 14000), rng.uniform(0.5e-5, 6e-5), rng.uniform(200, 600)]
        y = _outputs(new, g_new(x, u, p), x)
        q = u[1] / pd["M"]
        h = 2.0 / (1.0 + np.exp(pd["k_habr"] * (q - pd["q_pv_ref"]) / pd["q_pv_ref"]))
        assert y["h_habr"] == pytest.approx(h, rel=1e-14)
        for i in (1, 2, 3):
            c = (1 + pd["alpha_rec"] * (x[i - 1] - pd["P_t_ref"])) ** 4
            assert y[f"c_{i}"] == pytest.approx(c, rel=1e-14)
        assert y["Q_pv_1"] + y["Q_pv_2"] + y["Q_pv_3"] == pytest.approx(u[1], rel=1e-12)
        dx = np.array(f_new(x, u, p)).ravel()
        for i in (1, 2, 3):
            m_i = pd[f"M_{i}"]
            balance = y[f"Q_a_{i}"] + y[f"Q_pv_{i}"] - y[f"Q_v_{i}"]
            assert pd["C_l"] * m_i * dx[i - 1] == pytest.approx(balance, rel=1e-11, abs=1e-18)
        # the port volumes integrate the port flows; P_rec follows P_pv
        assert list(dx[7:]) == pytest.approx([y["Q_a"], y["Q_v"]], rel=1e-15)
        assert dx[3] == pytest.approx((y["P_pv"] - x[3]) / pd["tau_rec"], rel=1e-13)
        for i in (1, 2, 3):         # law 2's filters run alongside, acting on nothing here
            target = x[i - 1] + pd["beta_rec"] * (y["P_pv"] - x[i - 1])
            assert dx[3 + i] == pytest.approx((target - x[3 + i]) / pd["tau_rec"], rel=1e-12)
        # the buffer response: less portal flow, more arterial conductance, and back
        assert (h > 1.0) == (q < pd["q_pv_ref"])


def _recruited(values):
    new, f_new, g_new = _functions(NEW)
    p = _params(new, values)
    return new, f_new, g_new, p, dict(zip([v.name for v in new.parameters], p))


def test_recruitment_with_a_ceiling():
    """c_i = 1 + d_i/sqrt(1 + (k_sat d_i)^2), d_i = (1 + alpha_rec (P_s,i - P_t_ref))^4 - 1,
    P_s,i = P_t,i + beta_rec (P_rec - P_t,i): 1 at P_t_ref, Linehan's slope 4 alpha_rec there,
    rising monotonically with the distending pressure and never above c_max = 1 + 1/k_sat,
    which it approaches once the bed is fully recruited; and always positive."""
    values = {"law_rec": 1, "alpha_rec": 1.5e-3, "k_sat": 0.5, "beta_rec": 0.5,
              "P_t_ref": 829.3}
    new, f_new, g_new, p, pd = _recruited(values)
    c_max = 1 + 1 / pd["k_sat"]

    def c_at(p_t, p_rec):
        x = np.array([p_t, p_t, p_t, p_rec, 0.0, 0.0, 0.0, 0.0, 0.0])
        y = _outputs(new, g_new(x, [12000.0, 1.6e-5, 450.0], p), x)
        return y["c_1"], y

    # at the reference: 1, with Linehan's slope 4 alpha_rec (beta_rec of it from P_rec)
    p_t0, p_rec0 = 642.0, 2 * 829.3 - 642.0
    assert c_at(p_t0, p_rec0)[0] == pytest.approx(1.0, abs=1e-12)
    dp = 1e-2
    slope = (c_at(p_t0, p_rec0 + dp)[0] - c_at(p_t0, p_rec0 - dp)[0]) / (2 * dp)
    assert slope == pytest.approx(4 * pd["alpha_rec"] * pd["beta_rec"], rel=1e-6)
    # the formula, monotone, capped, positive
    grid = np.linspace(0.0, 6000.0, 601)
    cs = []
    for p_rec in grid:
        c, y = c_at(p_t0, p_rec)
        p_s = p_t0 + pd["beta_rec"] * (p_rec - p_t0)
        d = (1 + pd["alpha_rec"] * (p_s - pd["P_t_ref"])) ** 4 - 1
        assert c == pytest.approx(1 + d / np.sqrt(1 + (pd["k_sat"] * d) ** 2), rel=1e-13)
        assert y["c_1"] == y["c_2"] == y["c_3"]
        cs.append(c)
    cs = np.array(cs)
    assert np.all(cs > 0) and np.all(np.diff(cs[grid > p_rec0 - 1000]) > 0)
    assert cs.max() < c_max and cs[-1] > 0.99 * c_max          # 40 mmHg: fully recruited
    # the portal pressure is the one the recruited conductances need for the portal flow
    c, y = c_at(700.0, 2000.0)
    g = c / pd["R_pv"]
    assert y["P_pv"] == pytest.approx(700.0 + 1.6e-5 / g, rel=1e-13)


def test_no_ceiling_is_linehans_law_of_the_lobe_pressure():
    """law_rec = 1 with k_sat = 0 and beta_rec = 0 (their defaults): c_i = (1 + alpha_rec
    (P_t,i - P_t_ref))^4, the old law, whatever P_rec and P_d,i."""
    new, f_new, g_new, p, pd = _recruited({"law_rec": 1, "alpha_rec": 1.5e-3, "P_t_ref": 560.0})
    for p_t, p_rec in [(400.0, 900.0), (800.0, 3000.0), (1500.0, 100.0)]:
        x = np.array([p_t, p_t + 50, p_t + 100, p_rec, 5000.0, -3000.0, 0.0, 0.0, 0.0])
        y = _outputs(new, g_new(x, [12000.0, 1.6e-5, 450.0], p), x)
        for i in (1, 2, 3):
            c = (1 + pd["alpha_rec"] * (x[i - 1] - pd["P_t_ref"])) ** 4
            assert y[f"c_{i}"] == pytest.approx(c, rel=1e-14)


def test_the_one_sided_law_is_flat_below_its_reference_and_monotone_to_its_ceiling():
    """law_rec = 2 (the default): c_i = 1 + (c_max - 1) s_i^2/(1 + s_i^2), s_i =
    max(alpha_rec (P_d,i - P_t_ref), 0), of the filtered distending pressure P_d,i (a state):
    exactly 1 at and below the reference (no derecruitment, whatever the lobe and portal
    pressures), non-decreasing over the whole range of P_d,i (negative distending pressures
    included), C1 at the reference (the slopes from both sides 0), strictly rising above it to
    c_max, half the rise at 1/alpha_rec above; and P_d,i filters the lobe and portal pressures
    weighted by beta_rec."""
    values = {"alpha_rec": 6e-3, "c_max": 3.0, "beta_rec": 0.5, "P_t_ref": 829.3,
              "tau_rec": 1.0}
    new, f_new, g_new, p, pd = _recruited(values)
    assert pd["law_rec"] == 2.0

    def c_at(p_d, p_t=700.0, p_rec=1000.0):
        x = np.array([p_t, p_t, p_t, p_rec, p_d, p_d, p_d, 0.0, 0.0])
        return _outputs(new, g_new(x, [12000.0, 1.6e-5, 450.0], p), x)

    grid = np.linspace(-2.0e4, 2.0e4, 40001)        # -150 ... +150 mmHg, 1 Pa apart
    cs = np.array([c_at(p_d)["c_1"] for p_d in grid])
    below = grid <= pd["P_t_ref"]
    assert np.all(cs[below] == 1.0)
    assert np.all(np.diff(cs) >= 0.0)                            # monotone everywhere
    assert np.all(np.diff(cs[grid > pd["P_t_ref"]]) > 0.0)       # strictly above
    assert np.all(cs <= pd["c_max"]) and cs[-1] > 0.999 * pd["c_max"]
    s = pd["alpha_rec"] * (grid[~below] - pd["P_t_ref"])
    assert cs[~below] == pytest.approx(1 + (pd["c_max"] - 1) * s ** 2 / (1 + s ** 2), rel=1e-13)
    assert c_at(pd["P_t_ref"] + 1 / pd["alpha_rec"])["c_1"] == pytest.approx(2.0, rel=1e-12)
    # C1 at the reference: the one-sided slopes both vanish (quadratic start)
    for dp in (1e-1, 1e-2):
        up = (c_at(pd["P_t_ref"] + dp)["c_1"] - 1.0) / dp
        assert 0.0 <= up <= 2 * (pd["c_max"] - 1) * pd["alpha_rec"] ** 2 * dp * 1.001
    # the lobe and portal pressures act only through the filtered P_d,i, not within a beat
    for p_t, p_rec in [(-5000.0, -5000.0), (3000.0, 9000.0)]:
        assert c_at(700.0, p_t, p_rec)["c_1"] == 1.0
    # the filter: tau_rec dP_d,i/dt = P_t,i + beta_rec (P_pv - P_t,i) - P_d,i
    x = np.array([650.0, 700.0, 750.0, 1000.0, 900.0, 800.0, 700.0, 0.0, 0.0])
    u = [12000.0, 1.6e-5, 450.0]
    y = _outputs(new, g_new(x, u, p), x)
    dx = np.array(f_new(x, u, p)).ravel()
    for i in (1, 2, 3):
        target = x[i - 1] + pd["beta_rec"] * (y["P_pv"] - x[i - 1])
        assert dx[3 + i] == pytest.approx((target - x[3 + i]) / pd["tau_rec"], rel=1e-12)
    # the portal pressure is the one the recruited conductances need for the portal flow
    g = sum(pd[f"M_{i}"] / pd["M"] * y[f"c_{i}"] / pd["R_pv"] for i in (1, 2, 3))
    p_t = sum(pd[f"M_{i}"] / pd["M"] * y[f"c_{i}"] / pd["R_pv"] * x[i - 1] for i in (1, 2, 3))
    assert y["P_pv"] == pytest.approx((1.6e-5 + p_t) / g, rel=1e-13)
