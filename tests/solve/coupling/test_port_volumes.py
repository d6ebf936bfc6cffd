"""The conservative exchange at pressure ports (``volume:``): an artery ends in an RCR whose
venous side drains into a 1-D vein (Cosim.Terminals.RCRVenous, its outflow port with the
FMU's port volume V_port_out); the blood volume of vessels, FMU and the network's two free
ends is kept to round-off, the compiled loop equals its Python twin, and without the port
volume the exchange loses volume at O(dt^3) per step."""

import math

import numpy as np
import pytest

from cosim.model.boundary_conditions import Flow, Resistance
from cosim.model.components import Component, FMUComponent, Port
from cosim.model.components.library import model_fmu
from cosim.model.network import Network
from cosim.model.vessel import Vessel
from cosim.physics import Blood
from cosim.solve.master_reference import PythonMaster
from cosim.solve.solver import NetworkSolver


def _solver(volume: str | None, order: int = 2, dt: float = 5e-5) -> NetworkSolver:
    t = np.linspace(0.0, 0.8, 401)
    inflow = 6e-6 + 8e-6 * np.where(t < 0.3, np.sin(np.pi * t / 0.3), 0.0)
    from cosim.model.boundary_conditions import PeriodicTable
    rcr = Component(FMUComponent(model_fmu("Cosim.Terminals.RCRVenous"), "rcr",
                                 {"R_p": "2e8 Pa*s/m^3", "R_d": "1.2e9 Pa*s/m^3",
                                  "C": "1e-9 m^3/Pa", "P_C_0": "80 mmHg"}))
    artery_end = Port(rcr, flow="Q_in", pressure="P_in")
    vein_start = Port(rcr, flow="Q_out", pressure="P_out", flow_direction="out", volume=volume)
    vessels = [Vessel.artery("artery", 0.1, 5e-3, math.pi * 0.002**2, 3e7, P0=1e4),
               Vessel.vein("vein", 0.1, 5e-3, math.pi * 0.004**2, 300.0, P0=800.0)]
    net = Network.from_nodes(vessels, [("in", "a_end"), ("v_start", "out")],
                             {"in": Flow(PeriodicTable(t, inflow)), "a_end": artery_end,
                              "v_start": vein_start, "out": Resistance(2e6, P_out=600.0)})
    return NetworkSolver(net, Blood(), order=order, dt=dt)


def _total(s: NetworkSolver) -> float:
    """Blood in the vessels and the RCR, plus what left through the free ends."""
    inlet, outlet = s.vol[0], s.vol[3]          # (artery, start) in +x; (vein, end) in +x
    return s.volume() + s.components[0].fmu.get("V") - inlet + outlet


@pytest.mark.parametrize("order", [1, 2])
def test_the_port_volume_keeps_the_blood_to_round_off(order):
    s = _solver("V_port_out", order)
    s.advance(1)
    start = _total(s)
    s.advance(4000)
    assert abs(_total(s) - start) <= 1e-12 * s.volume()


def test_without_the_port_volume_the_exchange_loses_volume_at_third_order_per_step():
    lost = []
    for dt in (1e-4, 5e-5):
        s = _solver(None, dt=dt)
        s.advance(1)
        start = _total(s)
        s.advance(int(round(0.2 / dt)))
        lost.append(abs(_total(s) - start))
    assert lost[0] > 1e-12 * 1e-4                           # visible
    assert 3.0 < lost[0] / lost[1] < 5.0                    # O(dt^2) over a fixed time


@pytest.mark.parametrize("order", [1, 2])
def test_compiled_exchange_with_port_volumes_equals_its_python_twin(order):
    a = _solver("V_port_out", order)
    b = _solver("V_port_out", order)
    twin = PythonMaster(b)
    for _ in range(3):
        a.advance(40)
        for _ in range(40):
            twin.step()
        np.testing.assert_allclose(a.A, b.A, rtol=1e-12, atol=0)
        np.testing.assert_allclose(a.Q, b.Q, rtol=1e-10, atol=1e-16)
