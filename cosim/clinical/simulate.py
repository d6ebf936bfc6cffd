"""The one place where the clinical pipeline runs the 1-D network: :func:`simulate_network`.

Everything above this module describes a network as a :class:`Layout` (vessels between named
nodes, each vessel's reference area and stiffness) plus the end conditions, and gets back the
last periodic cycle at the probes. Every RCR end runs through the co-simulation master as
cosim's RCR FMU (``terminals="fmu"``, the default; :mod:`cosim.model.components`), with one FMU
instance per node and process that is reset, not re-extracted, between simulations;
``terminals="native"`` runs the compiled native RCR instead (same numbers to round-off).

A run starts from the mean-flow steady state (:mod:`cosim.solve.initial_state`) and stops at a
periodic state (``max |P_k - P_k-1| / pulse pressure <= tolerance`` between consecutive cycles
at every probe, :class:`~cosim.solve.observers.PeriodicState`; ERRATA item 8), never after a fixed
number of cycles: a run that does not become periodic within ``max_cycles`` is an error.
The sampling interval is the largest divisor of the period not above ``sample_interval``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cosim.model.boundary_conditions import RCR, EndCondition
from cosim.model.components import Component, FMUComponent, Port
from cosim.model.components.library import model_fmu
from cosim.core.errors import NumericalError
from cosim.solve.initial_state import apply_mean_flow_state
from cosim.model.network import Network
from cosim.solve.observers import PeriodicState, Probe
from cosim.physics.blood import Blood
from cosim.solve.run_loop import run
from cosim.solve.solver import NetworkSolver
from cosim.model.vessel import Vessel


COUNTER = {"runs": 0, "setup_s": 0.0, "wall_s": 0.0}
"""Simulations run in this process, their set-up time (network, solver, warm start) and total
wall time [s]: the per-simulation overhead figures of the benchmark."""


class PeriodicOrStalled(PeriodicState):
    """:class:`~cosim.solve.observers.PeriodicState` that also gives up early on a run that is not
    approaching a periodic state: after ``stall_cycles`` cycles with a change above
    ``stall_change`` (e.g. a choked or oscillating network), instead of running to
    ``max_cycles``."""

    stall_cycles: int = 4
    stall_change: float = 0.3

    def check(self, t, series):
        done = super().check(t, series)
        h = self.history
        if not done and len(h) + 1 >= self.stall_cycles and min(h[-3:]) > self.stall_change:
            self.reason = f"not approaching a periodic state (change {h[-1]:.3g})"
            return True
        return done


@dataclass(frozen=True)
class VesselLayout:
    """A vessel from node ``start`` to node ``end``: length [m], reference area A0 [m^2],
    stiffness beta [Pa/m] of ``p = P0 + beta (sqrt(A) - sqrt(A0))``, reference pressure P0 [Pa]."""

    name: str
    start: str
    end: str
    length: float
    A0: float
    beta: float
    P0: float = 1.0e4


@dataclass(frozen=True)
class Layout:
    vessels: tuple[VesselLayout, ...]
    probes: tuple[tuple[str, str, float], ...]     # (name, vessel, x / length)


@dataclass
class Simulation:
    """Last periodic cycle at each probe: ``t`` [s] from 0 to T and ``A``, ``Q``, ``u``, ``P``
    (SI) per probe name; cycles run, the final cycle-to-cycle change, wall time [s]."""

    t: np.ndarray
    data: dict
    cycles: int
    change: float
    wall: float
    setup_wall: float
    final: dict | None = None     # state at the end: cell pressures and flows, capacitor pressures


    def mean(self, probe: str, q: str) -> float:
        """Time average over the last cycle (trapezoid on the closed cycle)."""
        y = self.data[probe][q]
        return float(np.trapezoid(y, self.t) / (self.t[-1] - self.t[0]))


_RCR_FMUS: dict = {}
"""The RCR FMU components of this process by node name, reused between simulations."""


def _fmu_terminal(node: str, rcr: RCR):
    """A port to this process's RCR FMU instance of ``node``, set to ``rcr``'s parameters."""
    comp = _RCR_FMUS.get(node)
    if comp is None:
        comp = Component(FMUComponent(model_fmu("Cosim.Terminals.RCR"), f"terminal {node}"))
        _RCR_FMUS[node] = comp
    for k, v in (("R_p", rcr.R_p), ("R_d", rcr.R_d), ("C", rcr.C), ("P_out", rcr.P_out),
                 ("P_C_0", rcr.P_C0)):
        comp.fmu.set_parameter(k, v, key=f"{node}.{k}")
    comp.ports.clear()
    comp.initial_parameters.clear()
    return Port(comp, flow="Q_in", pressure="P_in")


def simulate_network(layout: Layout, conditions: dict[str, EndCondition], blood: Blood,
                     period: float, *, dx: float = 5e-3, tolerance: float = 1e-3,
                     max_cycles: int = 60, sample_interval: float = 1e-3,
                     order: int = 2, start: dict | None = None,
                     terminals: str = "fmu") -> Simulation:
    """Run the network to its periodic state; see the module docstring. ``conditions`` maps
    each free node to its end condition. ``start`` (a previous run's :attr:`Simulation.final`
    of the same layout, e.g. with another ``beta``) continues from that run's pressures, flows
    and capacitor pressures instead of the mean-flow state: the periodic state of a network
    with RCR ends does not depend on the start, only the number of cycles to reach it does.
    Raises NumericalError on failure or when no periodic state is reached."""
    t0 = time.perf_counter()
    vessels = [Vessel.artery(v.name, v.length, min(dx, v.length), v.A0, v.beta, P0=v.P0)
               for v in layout.vessels]
    if start is not None:
        conditions = {node: (RCR(c.R_p, c.R_d, c.C, c.P_out, start["P_C"][node])
                             if isinstance(c, RCR) and node in start["P_C"] else c)
                      for node, c in conditions.items()}
    native = dict(conditions)
    if terminals == "fmu":
        conditions = {node: _fmu_terminal(node, c) if isinstance(c, RCR) else c
                      for node, c in conditions.items()}
    net = Network.from_nodes(vessels, [(v.start, v.end) for v in layout.vessels], conditions)
    if start is not None:
        solver = NetworkSolver(net, blood, order=order, limiter="mc", threads=1,
                               initial_pressure=start["P"], initial_flow=start["Q"])
    else:
        solver = NetworkSolver(net, blood, order=order, limiter="mc", threads=1)
        apply_mean_flow_state(solver, period)
    per = max(1, int(np.ceil(period / sample_interval - 1e-9)))
    interval = period / per
    names = {v.name: v for v in layout.vessels}
    probes = [Probe(n, names[v].length * frac, v) for n, v, frac in layout.probes]
    stop = PeriodicOrStalled(period, tolerance, max_cycles)
    setup = time.perf_counter() - t0
    COUNTER["runs"] += 1
    COUNTER["setup_s"] += setup
    res = run(solver, probes=probes, stop=stop, sample_interval=interval, period=period)
    if not stop.converged:
        raise NumericalError(f"no periodic state: {stop.reason}",
                             vessel=layout.vessels[0].name, time=solver.t)
    sl = res.last_cycle()
    t = res.series.t[sl]
    data = {}
    for p in probes:
        d = res.probe(p.name)
        data[p.name] = {q: np.array(d[q][sl]) for q in ("A", "Q", "u", "P")}
    wall = time.perf_counter() - t0
    COUNTER["wall_s"] += wall
    final = {"P": np.concatenate([v.law.pressure(solver.A[solver.cells(i)])
                                  for i, v in enumerate(vessels)]),
             "Q": solver.Q.copy(), "P_C": {}}
    for (i, side), c in net.conditions.items():
        node = net.nodes[i][side]
        if isinstance(c, RCR):
            final["P_C"][node] = solver.capacitor_pressure(i, side)
        elif isinstance(native.get(node), RCR):        # the RCR FMU's capacitor
            final["P_C"][node] = c.component.fmu.get("P_C")
    return Simulation(t - t[0], data, int(round(t[-1] / period)), float(stop.history[-1]),
                      wall, setup, final)
