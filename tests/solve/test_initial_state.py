"""The mean-flow warm start: the steady state of the network under the mean inflow."""

from pathlib import Path

import numpy as np
import pytest

from cosim.io import loader
from cosim.model.boundary_conditions import RCR, Flow, Resistance
from cosim.solve.initial_state import apply_mean_flow_state
from cosim.model.network import Network
from cosim.numerics import codes
from cosim.physics.blood import Blood
from cosim.solve.run_loop import run
from cosim.solve.solver import NetworkSolver
from cosim.model.vessel import Vessel

REPO = Path(__file__).resolve().parents[2]


def test_steady_inflow_warm_start_is_the_steady_state():
    """Under a constant inflow the warm start is (nearly) the exact steady state: flows equal,
    capacitor at P_out + Q R_d, and the state hardly moves afterwards."""
    blood = Blood()
    vs = [Vessel.artery("p", 0.1, 2e-3, 3e-5, 3e7), Vessel.artery("a", 0.1, 2e-3, 1.5e-5, 4e7),
          Vessel.artery("b", 0.1, 2e-3, 1.5e-5, 4e7)]
    Q0 = 4e-6
    net = Network.from_nodes(vs, [("in", "j"), ("j", "o1"), ("j", "o2")],
                             {"in": Flow(Q0), "o1": RCR(2e8, 2e9, 1e-10), "o2": Resistance(2.2e9)})
    s = NetworkSolver(net, blood, order=2)
    assert apply_mean_flow_state(s)
    np.testing.assert_allclose(s.Q[s.cells("p")], Q0)
    np.testing.assert_allclose(s.Q[s.cells("a")] + s.Q[s.cells("b")], Q0)
    pc = s.end_st[2 * 1 + 1, codes.ST_PC]
    assert pc == pytest.approx(s.Q[s.cells("a")][0] * 2e9, rel=1e-12)
    A0 = s.A.copy()
    for _ in range(20):
        s.advance_chunk(200)
    assert np.max(np.abs(s.A / A0 - 1)) < 2e-3      # convective terms were neglected


def test_warm_start_is_close_to_the_periodic_mean():
    scen = loader.load(REPO / "scenarios" / "single_artery_cca.yaml")
    s = scen.solver()                                 # initial_state: mean_flow (default)
    probes = scen.probes()
    j = [p.name for p in probes].index("common_carotid_artery@x2")
    P_start = s.sample(s.probe_plan(np.array([0]), np.array([probes[j].x])))[3, 0]
    res = run(s, probes=probes, stop=scen.stop, sample_interval=scen.sample_interval,
              period=scen.period)
    P_mean = res.series.values("P")[res.last_cycle(), j].mean()
    assert P_start == pytest.approx(P_mean, rel=0.03)


def test_the_warm_start_of_a_long_chain_is_a_sparse_solve():
    """A chain of 5,000 vessels (5,001 nodes; a dense Kirchhoff matrix would be 200 MB, and
    3.2 GB at 20,000 vessels) warm-starts to the chain's exact steady state: one flow through
    every vessel, pressures falling along the chain to the outlet's resistance."""
    n = 5000
    vs = [Vessel.artery(f"v{i}", 0.01, 5e-3, 1.5e-5, 4e7) for i in range(n)]
    Q0 = 2e-6
    net = Network.from_nodes(vs, [(f"n{i}", f"n{i + 1}") for i in range(n)],
                             {"n0": Flow(Q0), f"n{n}": Resistance(1e9)})
    s = NetworkSolver(net, Blood(), order=1)
    import tracemalloc
    tracemalloc.start()
    assert apply_mean_flow_state(s)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50e6, peak           # dense: 200 MB for the matrix alone
    np.testing.assert_allclose(s.Q, Q0, rtol=1e-9)
    R_v = float(np.sum(s.blood.rho * s.kf[0] / vs[0].law.A0**2) * vs[0].dx)   # one vessel
    P_in = s.sample(s.probe_plan(np.array([0]), np.array([0.0])))[3, 0]
    P_out = s.sample(s.probe_plan(np.array([n - 1]), np.array([0.01])))[3, 0]
    assert P_in == pytest.approx(Q0 * (1e9 + n * R_v), rel=1e-3)
    assert Q0 * 1e9 < P_out < Q0 * (1e9 + R_v)          # within the last vessel


def test_an_open_reflection_end_warm_starts_as_a_held_pressure():
    """openBF's reflection outlet with R_t = -1 (an open end) holds its pressure at P0 in the
    steady state; R_t = 1 (closed) carries no flow."""
    from cosim.model.boundary_conditions import Reflection
    for rt in (-1.0, 1.0):
        v = Vessel.artery("v", 0.1, 5e-3, 1.5e-5, 4e7)
        net = Network.from_nodes([v], [("in", "out")], {"in": Flow(2e-6), "out": Reflection(rt)})
        s = NetworkSolver(net, Blood(), order=1)
        ok = apply_mean_flow_state(s)
        if rt < 0:
            assert ok
            np.testing.assert_allclose(s.Q, 2e-6, rtol=1e-9)
            P_out = s.sample(s.probe_plan(np.array([0]), np.array([0.1])))[3, 0]
            assert abs(P_out - float(v.law.P0[-1])) < 2e-6 * 1e8
        else:
            assert not ok          # a flow into a closed vessel has no steady state


def _bifurcation(outlet2, outlet1=RCR(2e8, 2e9, 1e-10)):
    vs = [Vessel.artery("p", 0.1, 2e-3, 3e-5, 3e7), Vessel.artery("a", 0.1, 2e-3, 1.5e-5, 4e7),
          Vessel.artery("b", 0.1, 2e-3, 1.5e-5, 4e7)]
    net = Network.from_nodes(vs, [("in", "j"), ("j", "o1"), ("j", "o2")],
                             {"in": Flow(4e-6), "o1": outlet1, "o2": outlet2})
    return NetworkSolver(net, Blood(), order=2)


def test_the_dense_solve_of_a_small_network_is_the_sparse_one(monkeypatch):
    """Small networks are solved dense (no scipy import at start-up), large ones sparse: the
    same state to round-off, and a network with a part that holds no pressure (flows in and
    out only: its level is undetermined) is refused by both."""
    from cosim.solve import initial_state
    states = []
    for dense_nodes in (initial_state.DENSE_NODES, 0):
        monkeypatch.setattr(initial_state, "DENSE_NODES", dense_nodes)
        s = _bifurcation(Resistance(2.2e9))
        assert apply_mean_flow_state(s)
        states.append((s.A.copy(), s.Q.copy(), s.end_st.copy()))
        assert not apply_mean_flow_state(_bifurcation(Flow(-1e-6), Flow(-3e-6)))
    for dense, sparse in zip(*states):
        np.testing.assert_allclose(dense, sparse, rtol=1e-12, atol=0)
