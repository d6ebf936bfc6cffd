"""The baroreflex of Cosim.Organs.Heart and its effectors in Cosim.Organs.SystemicBeds.

Heart: tau_baro dP_baro/dt = P_ao - P_baro; e = S_baro tanh((P_set - P_baro)/S_baro); the
ventricular end-systolic elastances E_max (1 + G_E e); the outputs dR_baro = G_R e, which the
systemic beds take as the relative change of their arteriolar resistances, (1 + dR_baro) R_d_k,
and dV_baro = G_V e, the unstressed volume their venous pool moves into its stressed volume
(tau_V dV_s/dt = dV_baro - V_s, the blood volume kept). Off (G_E = G_R = G_V = 0, the
defaults) the heart is the model without reflex, and dR_baro = dV_baro = 0."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cosim.lumped.closed_loop import MMHG, load


def _p(model, **values):
    return np.array([values.get(v.name, v.start) for v in model.parameters], dtype=float)


def _eval(model, x, u, p):
    g = ca.Function("g", [model.x, model.u, model.p], [model.out])
    f = ca.Function("f", [model.x, model.u, model.p], [model.ode])
    y = dict(zip([v.name for v in model.outputs], np.array(g(x, u, p)).ravel()))
    dx = dict(zip([v.name for v in model.states], np.array(f(x, u, p)).ravel()))
    return y, dx


def _heart_state(heart, p, phi, p_baro):
    x0 = np.array(ca.Function("x0", [heart.p], [heart.x0])(p)).ravel()
    names = [v.name for v in heart.states]
    x0[names.index("phi")], x0[names.index("P_baro")] = phi, p_baro
    return x0


def test_reflex_off_by_default_changes_nothing():
    heart = load("Cosim.Organs.Heart")
    p = _p(heart)
    d = dict(zip([v.name for v in heart.parameters], p))
    assert d["G_E"] == 0.0 and d["G_R"] == 0.0 and d["G_V"] == 0.0
    assert d["G_R_spl"] == 0.0 and d["G_V_spl"] == 0.0
    for p_baro in (6000.0, 12000.0, 20000.0):
        y, _ = _eval(heart, _heart_state(heart, p, 0.39, p_baro), [1.2e4, 500.0], p)
        assert y["dR_baro"] == 0.0 and y["dV_baro"] == 0.0 and y["f_E"] == 1.0
        assert y["dR_baro_spl"] == 0.0 and y["dV_baro_spl"] == 0.0
        y_ref, _ = _eval(heart, _heart_state(heart, p, 0.39, 12000.0), [1.2e4, 500.0], p)
        assert y["E_lv"] == y_ref["E_lv"] and y["Q_ao"] == y_ref["Q_ao"]


def test_reflex_formulas_and_saturation():
    heart = load("Cosim.Organs.Heart")
    p = _p(heart, G_E=1.35e-4, G_R=1.05e-4, G_V=1.05e-7, G_R_spl=3.25e-4, G_V_spl=9.75e-8,
           P_set=12015.0)
    d = dict(zip([v.name for v in heart.parameters], p))
    e_prev = None
    for p_baro in np.linspace(6000.0, 18000.0, 25):
        x = _heart_state(heart, p, 0.39, p_baro)     # near the left ventricle's peak elastance
        y, dx = _eval(heart, x, [1.1e4, 500.0], p)
        e = d["S_baro"] * np.tanh((d["P_set"] - p_baro) / d["S_baro"])
        assert y["e_baro"] == pytest.approx(e, rel=1e-13, abs=1e-9)
        assert y["dR_baro"] == pytest.approx(d["G_R"] * e, rel=1e-13, abs=1e-15)
        assert y["f_E"] == pytest.approx(1 + d["G_E"] * e, rel=1e-13)
        assert y["dV_baro"] == pytest.approx(d["G_V"] * e, rel=1e-13, abs=1e-20)
        assert y["dR_baro_spl"] == pytest.approx(d["G_R_spl"] * e, rel=1e-13, abs=1e-15)
        assert y["dV_baro_spl"] == pytest.approx(d["G_V_spl"] * e, rel=1e-13, abs=1e-20)
        assert abs(y["e_baro"]) < d["S_baro"]
        assert dx["P_baro"] == pytest.approx((1.1e4 - p_baro) / d["tau_baro"], rel=1e-13)
        a = (y["E_lv"] - d["E_min_lv"]) / (y["f_E"] * d["E_max_lv"] - d["E_min_lv"])
        b = (y["E_rv"] - d["E_min_rv"]) / (y["f_E"] * d["E_max_rv"] - d["E_min_rv"])
        assert a == pytest.approx(b, rel=1e-12) and 0.5 < a <= 1.0   # the same activation
        if e_prev is not None:
            assert e < e_prev                       # a higher pressure, less sympathetic drive
        e_prev = e
    # at the set point nothing changes; 10 mmHg below it (tanh(10/18) = 0.91 of the linear
    # response): +16 % contractility (1.8 %/mmHg), +13 % resistance (1.4 %/mmHg)
    y, _ = _eval(heart, _heart_state(heart, p, 0.39, d["P_set"]), [1.1e4, 500.0], p)
    assert y["dR_baro"] == 0.0 and y["f_E"] == 1.0
    y, _ = _eval(heart, _heart_state(heart, p, 0.39, d["P_set"] - 10 * MMHG), [1.1e4, 500.0], p)
    assert y["f_E"] == pytest.approx(1.164, abs=0.002)
    assert y["dR_baro"] == pytest.approx(0.127, abs=0.002)


def test_the_beds_resistances_follow_the_reflex():
    beds = load("Cosim.Organs.SystemicBeds")
    p = _p(beds)
    d = dict(zip([v.name for v in beds.parameters], p))
    keys = ["car_l", "car_r", "bra_l", "bra_r", "ren_l", "ren_r", "ili_l", "ili_r"]
    rng = np.random.default_rng(3)
    states = [v.name for v in beds.states]
    assert states == [f"P_C_{k}" for k in keys] + ["V_s", "P_sv", "V_port_ven"]
    inputs = [v.name for v in beds.inputs]
    for dr, dv, v_s in ((0.0, 0.0, 0.0), (0.1, 2e-4, 5e-5), (-0.2, -1e-4, 0.0)):
        x = np.concatenate([rng.uniform(8000.0, 11000.0, 8), [v_s, 800.0, 0.0]])
        u = dict(zip(inputs, [5e-6] * len(inputs)))
        u.update({"dR_baro": dr, "dV_baro": dv, "P_ven": 500.0})
        y, dx = _eval(beds, x, [u[n] for n in inputs], p)
        want = sum((x[i] - x[9]) / ((1 + dr) * d[f"R_d_{k}"]) for i, k in enumerate(keys))
        assert y["Q_beds"] == pytest.approx(want, rel=1e-13)
        for i, k in enumerate(keys):
            inflow = (x[i] - x[9]) / ((1 + dr) * d[f"R_d_{k}"])
            assert dx[f"P_C_{k}"] == pytest.approx((5e-6 - inflow) / d[f"C_{k}"], rel=1e-12)
        # the pool's unstressed volume follows dV_baro; its blood goes into the stressed volume
        assert dx["V_s"] == pytest.approx((dv - v_s) / d["tau_V"], rel=1e-13, abs=1e-22)
        dv_total = (sum(d[f"C_{k}"] * dx[f"P_C_{k}"] for k in keys) - dx["V_s"]
                    + d["C_sv"] * dx["P_sv"])
        assert dv_total == pytest.approx(8 * 5e-6 - y["Q_ven"], rel=1e-12)
        assert y["V_total"] == pytest.approx(
            sum(d[f"V_0_{k}"] + d[f"C_{k}"] * x[i] for i, k in enumerate(keys))
            + d["V_0_sv"] - v_s + d["C_sv"] * x[9], rel=1e-14)


def test_the_splanchnic_beds_follow_the_reflex_and_keep_their_blood():
    """Cosim.Organs.Splanchnic's half of the reflex: the arteriolar resistances R_a_gut, R_a_spl
    become (1 + dR_baro) R_a_b, and the unstressed volume V_s (tau_V dV_s/dt = dV_baro - V_s)
    moves into the stressed volume of the veins, shared as their compliances: the blood stays
    in the compartment (dV_total/dt = inflow - outflow). Off (dR_baro = dV_baro = V_s = 0) the
    equations are those without reflex."""
    spl = load("Cosim.Organs.Splanchnic")
    p = _p(spl)
    d = dict(zip([v.name for v in spl.parameters], p))
    assert [v.name for v in spl.states] == ["P_a_gut", "P_v_gut", "P_a_spl", "P_v_spl", "V_s",
                                            "V_port_pv"]
    inputs = [v.name for v in spl.inputs]
    assert inputs == ["Q_sma", "Q_spl", "dR_baro", "dV_baro", "P_pv_in"]
    for dr, dv, v_s in ((0.0, 0.0, 0.0), (0.2, 1.5e-4, 4e-5), (-0.3, -1e-4, 2e-5)):
        x = np.array([9000.0, 1300.0, 8900.0, 1250.0, v_s, 0.0])
        u = {"Q_sma": 1.1e-5, "Q_spl": 5e-6, "dR_baro": dr, "dV_baro": dv, "P_pv_in": 1000.0}
        y, dx = _eval(spl, x, [u[n] for n in inputs], p)
        w_gut = d["C_v_gut"] / (d["C_v_gut"] + d["C_v_spl"])
        shift = (dv - v_s) / d["tau_V"]
        assert dx["V_s"] == pytest.approx(shift, rel=1e-13, abs=1e-22)
        for b, a_i, v_i, q in (("gut", 0, 1, "Q_sma"), ("spl", 2, 3, "Q_spl")):
            cap = (x[a_i] - x[v_i]) / ((1 + dr) * d[f"R_a_{b}"])
            w = w_gut if b == "gut" else 1 - w_gut
            assert dx[f"P_a_{b}"] == pytest.approx((u[q] - cap) / d[f"C_a_{b}"], rel=1e-12)
            out = (x[v_i] - 1000.0) / d[f"R_v_{b}"]
            assert dx[f"P_v_{b}"] == pytest.approx((cap - out + w * shift) / d[f"C_v_{b}"],
                                                   rel=1e-12)
        dv_total = (d["C_a_gut"] * dx["P_a_gut"] + d["C_v_gut"] * dx["P_v_gut"]
                    + d["C_a_spl"] * dx["P_a_spl"] + d["C_v_spl"] * dx["P_v_spl"] - dx["V_s"])
        assert dv_total == pytest.approx(1.6e-5 - y["Q_pv_out"], rel=1e-11)
        assert y["V_total"] == pytest.approx(
            d["V_0_gut"] + d["C_a_gut"] * x[0] + d["C_v_gut"] * x[1] + d["V_0_spl"]
            + d["C_a_spl"] * x[2] + d["C_v_spl"] * x[3] - v_s, rel=1e-14)
