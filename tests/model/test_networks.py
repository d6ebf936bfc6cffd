"""Junctions: conservation, total-pressure continuity, reflection at a junction, network checks."""

import math

import numpy as np
import pytest

from cosim.model.boundary_conditions import RCR, Closed, Flow, NonReflecting, Pressure
from cosim.core.errors import InputError
from cosim.model.network import Network
from cosim.physics.blood import Blood
from cosim.physics import tube_laws as tl
from cosim.solve.solver import NetworkSolver
from cosim.model.vessel import Vessel

from helpers import INVISCID, boileau_pulse_artery_params

BLOOD = Blood(rho=1060.0, mu=0.004)


def _artery(name, A0, beta, L=0.1, dx=2e-3):
    return Vessel.artery(name, L, dx, A0, beta)


def _vein(name, A0, K, L=0.1, dx=2e-3):
    return Vessel.vein(name, L, dx, A0, K)


def _layouts(law):
    mk = _artery if law == "artery" else _vein
    k1, k2 = (4e6, 9e6) if law == "artery" else (300.0, 500.0)
    a = 3e-4 if law == "artery" else 2e-4
    return {
        "bifurcation": ([mk("p", a, k1), mk("d1", 0.6 * a, k2), mk("d2", 0.4 * a, k1)],
                        [("in", "j"), ("j", "o1"), ("j", "o2")], ["in"], ["o1", "o2"]),
        "confluence": ([mk("a", 0.5 * a, k1), mk("b", 0.7 * a, k2), mk("c", a, k1)],
                       [("i1", "j"), ("i2", "j"), ("j", "o")], ["i1", "i2"], ["o"]),
        "joint": ([mk("a", a, k1), mk("b", 0.5 * a, k2)], [("in", "j"), ("j", "o")], ["in"],
                  ["o"]),
        "four-way": ([mk("p", a, k1), mk("d1", 0.4 * a, k2), mk("d2", 0.3 * a, k1),
                      mk("d3", 0.5 * a, k2)],
                     [("in", "j"), ("j", "o1"), ("j", "o2"), ("j", "o3")], ["in"],
                     ["o1", "o2", "o3"]),
    }


def _junction_residuals(s: NetworkSolver, q_scale):
    s.refresh_end_states()
    out = []
    for j in s.network.junctions:
        es = [2 * i + side for i, side in j.ends]
        q = np.array([(1 if e % 2 else -1) * s.endA[e] * s.endU[e] for e in es])
        H = []
        for e in es:
            i, c = e // 2, (s.off[e // 2] if e % 2 == 0 else s.off[e // 2 + 1] - 1)
            p = tl.pressure(s.law[i], s.endA[e], s.A0[c], s.K[c], s.P0[c])
            H.append(p + 0.5 * s.blood.rho * s.endU[e] ** 2)
        out.append((abs(q.sum()) / max(np.abs(q).max(), q_scale), np.ptp(H) / max(np.abs(H).max(), 1e3)))  # 1e3 Pa: a pressure scale
    return out


@pytest.mark.parametrize("law", ["artery", "vein"])
@pytest.mark.parametrize("layout", ["bifurcation", "confluence", "joint", "four-way"])
@pytest.mark.parametrize("order", [1, 2])
def test_junction_conserves_mass_and_total_pressure(law, layout, order):
    vessels, nodes, inlets, outlets = _layouts(law)[layout]
    q_amp = 2e-5 if law == "artery" else 2e-6
    conds = {n: Flow(lambda t: q_amp * np.sin(30 * t) ** 2) for n in inlets}
    conds.update({n: RCR(1e7, 1e8, 1e-9) if law == "artery" else Pressure(0.0) for n in outlets})
    net = Network.from_nodes(vessels, nodes, conds)
    s = NetworkSolver(net, BLOOD, order=order)
    V0 = s.volume()
    worst_q = worst_h = 0.0
    for _ in range(300):
        s.advance(1)
        for rq, rh in _junction_residuals(s, q_amp):   # round-off relative to the flow scale
            worst_q, worst_h = max(worst_q, rq), max(worst_h, rh)
    assert worst_q < 1e-12, worst_q       # mass: round-off (u = W - s I(A) cancels digits)
    assert worst_h < 1e-11, worst_h       # total pressure: Newton tolerance
    assert s.volume() - V0 == pytest.approx(s.boundary_volume_in(), abs=1e-14 * V0)
    assert s.counters()["newton_iterations_junctions"] > 0


def test_closed_network_conserves_volume_to_round_off():
    vessels, nodes, _, _ = _layouts("artery")["bifurcation"]
    conds = {"in": Closed(), "o1": Closed(), "o2": Closed()}
    s = NetworkSolver(Network.from_nodes(vessels, nodes, conds), BLOOD, order=2,
                      initial_pressure={"p": 1.2e4}, )
    V0 = s.volume()
    for _ in range(40):
        s.advance_chunk(100)
    assert abs(s.volume() - V0) <= 1e-14 * V0
    assert np.abs(s.Q).max() > 1e-6


def _reflection_run(d_area_factor, d_beta_factor):
    A0, beta, c0 = boileau_pulse_artery_params()
    dx = 2e-3
    parent = Vessel.artery("parent", 1.0, dx, A0, beta)
    d = [Vessel.artery(f"d{i}", 1.0, dx, A0 * d_area_factor, beta * d_beta_factor) for i in (1, 2)]
    conds = {"in": Flow(lambda t: 1e-7 * np.exp(-1e4 * (t - 0.05) ** 2)),
             "o1": NonReflecting(), "o2": NonReflecting()}
    net = Network.from_nodes([parent] + d, [("in", "j"), ("j", "o1"), ("j", "o2")], conds)
    s = NetworkSolver(net, INVISCID, order=2, limiter="mc")
    plan = s.probe_plan(np.array([0, 1]), np.array([0.7, 0.3]))
    t, P = [], []
    while s.t < 0.42:
        s.advance_chunk(2)
        t.append(s.t)
        P.append(s.sample(plan)[3])
    t, P = np.array(t), np.array(P)
    Y0 = A0 / (INVISCID.rho * c0)
    cd = math.sqrt(beta * d_beta_factor * math.sqrt(A0 * d_area_factor) / (2 * INVISCID.rho))
    Yd = A0 * d_area_factor / (INVISCID.rho * cd)
    R = (Y0 - 2 * Yd) / (Y0 + 2 * Yd)
    t_split = 0.05 + 1.0 / c0   # midway between the incident (0.7/c0) and reflected (1.3/c0) pulse
    inc = P[t < t_split, 0]
    ref = P[t >= t_split, 0]
    R_meas = (ref.max() if R > 0 else ref.min()) / inc.max() if abs(R) > 1e-9 else \
        max(ref.max(), -ref.min()) / inc.max()
    T_meas = P[:, 1].max() / inc.max()
    return R, R_meas, T_meas


@pytest.mark.parametrize("area,beta", [(0.25, 1.0), (0.8, 1.0), (0.5, 3.0)])
def test_reflection_coefficient_at_a_bifurcation(area, beta):
    """Linear theory: R = (Y0 - sum Yd) / (Y0 + sum Yd), Y = A0/(rho c0); transmitted 1 + R."""
    R, R_meas, T_meas = _reflection_run(area, beta)
    assert abs(R) > 0.05
    assert R_meas == pytest.approx(R, rel=0.02), (R, R_meas)
    assert T_meas == pytest.approx(1 + R, rel=0.02), (1 + R, T_meas)


def test_matched_bifurcation_reflects_nothing_visible():
    # Y_d = Y0 / 2: half the area, beta x 2^(1/2)
    R, R_meas, _ = _reflection_run(0.5, math.sqrt(2.0))
    assert abs(R) < 1e-12
    assert abs(R_meas) < 1e-3


@pytest.mark.parametrize("nodes,conds,match", [
    ([("a", "j"), ("j", "b")], {"a": Flow(1e-6)}, "node 'b' has no condition"),
    ([("a", "j"), ("j", "b")], {"a": Flow(1e-6), "b": Closed(), "j": Closed()},
     "joins 2 vessels .* takes no condition"),
    ([("a", "b"), ("c", "d")], {"a": Flow(1e-6), "b": Closed(), "c": Closed(), "d": Closed()},
     "not connected"),
    ([("a", "j"), ("j", "b")], {"a": Flow(1e-6), "b": Closed(), "zz": Closed()},
     "no vessel touches"),
    ([("a", "a"), ("a", "b")], {"b": Closed()}, "starts and ends at the same node"),
])
def test_bad_networks(nodes, conds, match):
    vs = [_artery("v1", 3e-4, 4e6), _artery("v2", 3e-4, 4e6)]
    with pytest.raises(InputError, match=match):
        Network.from_nodes(vs, nodes, conds, source="net.yaml")
