"""One subject's 1-D network, built once and reused across parameter changes.

:class:`SubjectModel` packs the network of :mod:`.anatomy` (per-vessel ``beta`` from
:mod:`.stiffness`, inflow from :mod:`.inflow`, a native RCR at every outlet) into one
:class:`~cosim.solve.solver.NetworkSolver` and keeps it: a new set of parameters changes, in
place, the outlets' Windkessel parameters (``solver.end_par``), the inflow waveform (the
``Flow`` condition's table) and the stiffness (every ``beta`` scales with the subject factor
``s``: the packed ``K``, ``fK``, ``1/K``, ``sqrt(K/rho)``, ``sqrt(rho/K)`` and the vessel laws'
``k`` are multiplied, the areas re-derived from the current pressures so that the state stays
near the periodic one). Each :meth:`SubjectModel.run` continues from the previous run's
periodic state (cells and capacitors) and stops at the new periodic state
(``max |P_k - P_k-1| / pulse pressure <= tolerance`` at every probe). Tested against a freshly
built solver (``tests/clinical/test_physiological_model.py``).

Scheme: second order (MC limiter), cells of ``dx = 2.5 cm`` (one or two per short vessel),
automatic time step; blood ``rho = 1060 kg/m^3``, ``mu = 0.0035 Pa s``, ``K_f = 22 pi mu/rho``;
the tube law's reference pressure ``P0 = 80 mmHg`` (the measured diameters are taken as those
at 80 mmHg).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from cosim.core.errors import NumericalError
from cosim.model.boundary_conditions import RCR, Flow
from cosim.model.network import Network
from cosim.model.vessel import Vessel
from cosim.numerics import codes
from cosim.physics.blood import Blood
from cosim.solve.initial_state import apply_mean_flow_state
from cosim.solve.observers import Probe
from cosim.solve.run_loop import run
from cosim.solve.solver import NetworkSolver

from cosim.clinical.simulate import PeriodicOrStalled

from . import anatomy, inflow, stiffness

MMHG = 133.322387415
BLOOD = Blood(1060.0, 0.0035, 9.0)
P_REF = 80 * MMHG
DX = 0.025
SAMPLE = 2e-3

COUNTER = {"runs": 0, "cycles": 0, "wall_s": 0.0, "builds": 0}


@dataclass
class Cycle:
    """The last periodic cycle: ``t`` [s] from 0 to T; per probe ``P``, ``Q``, ``u`` (SI)."""

    t: np.ndarray
    data: dict
    cycles: int
    change: float

    def mean(self, probe: str, q: str) -> float:
        y = self.data[probe][q]
        return float(np.trapezoid(y, self.t) / (self.t[-1] - self.t[0]))


def probes_for(segments) -> list[Probe]:
    """Probes at the measurement sites (``site:<site>``) and at every vessel's end
    (``<vessel>@end``: the outlets' pressures and, with the root, every node of the network)."""
    out = [Probe(f"site:{s}", dict((g.name, g.length) for g in segments)[v] * f, v)
           for s, (v, f) in anatomy.SITES.items()]
    out += [Probe(f"{g.name}@end", g.length, g.name) for g in segments]
    return out


class SubjectModel:
    """See the module docstring. ``radii`` maps vessel -> reference radius [m]."""

    def __init__(self, radii: dict, period: float, s: float, cardiac_output: float,
                 terminals: dict, *, order: int = 2, vessel_factors: dict | None = None,
                 ejection_scale: float = 1.0):
        """``vessel_factors`` (vessel -> factor on its ``beta``) and ``ejection_scale`` (on
        the ejection time) are 1 in the calibrated model; the model-error cohort
        (:mod:`.synthetic`) draws them."""
        t0 = time.perf_counter()
        self.period, self.s, self.radii = period, s, dict(radii)
        self.ejection_scale = ejection_scale
        self.segments = anatomy.SEGMENTS
        vessels = []
        for g in self.segments:
            r = radii[g.name]
            f = 1.0 if vessel_factors is None else vessel_factors.get(g.name, 1.0)
            vessels.append(Vessel.artery(g.name, g.length, min(DX, g.length), math.pi * r * r,
                                         f * stiffness.beta(r, s), P0=P_REF))
        self.inlet = Flow(inflow.root_flow(cardiac_output, period,
                                           ejection_scale=ejection_scale))
        conditions = {anatomy.INLET: self.inlet}
        for node, (R_p, R_d, C, P_out) in terminals.items():
            conditions[node] = RCR(R_p, R_d, C, P_out, P_C0=P_out + 90 * MMHG)
        net = Network.from_nodes(vessels, [(g.start, g.end) for g in self.segments], conditions)
        self.solver = NetworkSolver(net, BLOOD, order=order, limiter="mc", threads=1)
        apply_mean_flow_state(self.solver, period)
        self.end_of = {}
        for (i, side), c in net.conditions.items():
            self.end_of[net.nodes[i][side]] = 2 * i + side
        self.probes = probes_for(self.segments)
        self.terminals = dict(terminals)
        self.cardiac_output = cardiac_output
        self.build_wall = time.perf_counter() - t0
        COUNTER["builds"] += 1

    # -- parameters, in place ------------------------------------------------------------
    def set_terminals(self, terminals: dict) -> None:
        """``node -> (R_p, R_d, C, P_out)`` into the packed end parameters."""
        for node, (R_p, R_d, C, P_out) in terminals.items():
            p = self.solver.end_par[self.end_of[node]]
            p[codes.PAR_R], p[codes.PAR_RD], p[codes.PAR_C], p[codes.PAR_POUT] = R_p, R_d, C, P_out
        self.terminals.update(terminals)

    def set_cardiac_output(self, cardiac_output: float) -> None:
        if cardiac_output != self.cardiac_output:
            self.inlet.waveform = inflow.root_flow(cardiac_output, self.period,
                                                   ejection_scale=self.ejection_scale)
            self.cardiac_output = cardiac_output

    def set_stiffness(self, s: float) -> None:
        """Scale every ``beta`` by ``s / s_current`` in place (module docstring)."""
        f = s / self.s
        if f == 1.0:
            return
        sv = self.solver
        P = self.pressures()
        sv.K[...] *= f
        sv.fK[...] *= f
        sv.iK[...] /= f
        sv.cK[...] *= math.sqrt(f)
        sv.icK[...] /= math.sqrt(f)
        for i, v in enumerate(sv.network.vessels):
            v.law.k[...] *= f
            sl = sv.cells(i)
            sv.A[sl] = v.law.area(P[sl])
        sv.reset_incoming_invariants()
        if not sv.fixed_dt:
            sv.set_dt(sv.stable_dt(), counted=False)
        self.s = s

    def shift_pressure(self, dP: float) -> None:
        """Move the state's pressure level by ``dP`` [Pa] (cells and capacitors): after the
        resistances were scaled to move the mean pressure by ``dP``, this starts the run near
        its new periodic state instead of waiting for the capacitors to charge."""
        sv = self.solver
        P = self.pressures() + dP
        for i, v in enumerate(sv.network.vessels):
            sl = sv.cells(i)
            sv.A[sl] = v.law.area(P[sl])
        for e in self.end_of.values():
            if sv.end_kind[e] == codes.END_RCR:
                sv.end_st[e, codes.ST_PC] += dP

    def take_state(self, other: "SubjectModel") -> None:
        """Start from ``other``'s state (same network layout, other radii): every cell keeps
        its pressure and flow (the areas re-derived from this model's tube laws), every end
        its capacitor pressure; a run then reaches the new periodic state in a few cycles."""
        sv, P = self.solver, other.pressures()
        for i, v in enumerate(sv.network.vessels):
            sl = sv.cells(i)
            sv.A[sl] = v.law.area(P[sl])
        sv.Q[:] = other.solver.Q
        sv.end_st[:] = other.solver.end_st
        sv.reset_incoming_invariants()

    def pressures(self) -> np.ndarray:
        sv = self.solver
        return np.concatenate([v.law.pressure(sv.A[sv.cells(i)])
                               for i, v in enumerate(sv.network.vessels)])

    def characteristic_impedance(self, vessel: str) -> float:
        """``rho c0 / A0`` [Pa s/m^3] of a vessel at the current stiffness."""
        r = self.radii[vessel]
        return BLOOD.rho * stiffness.wave_speed(r, self.s, BLOOD.rho) / (math.pi * r * r)

    def capacitor_pressure(self, node: str) -> float:
        return float(self.solver.end_st[self.end_of[node], codes.ST_PC])

    # -- running ---------------------------------------------------------------------------
    def run(self, tolerance: float = 1e-3, max_cycles: int = 40) -> Cycle:
        """Continue to the periodic state under the current parameters (module docstring).
        Raises NumericalError when none is reached."""
        t0 = time.perf_counter()
        sv = self.solver
        sv.t_start, sv.n = 0.0, 0        # the state is at a cycle boundary: restart the clock
        per = max(1, int(math.ceil(self.period / SAMPLE - 1e-9)))
        interval = self.period / per
        stop = PeriodicOrStalled(self.period, tolerance, max_cycles)
        res = run(sv, probes=self.probes, stop=stop, sample_interval=interval,
                  period=self.period)
        COUNTER["runs"] += 1
        COUNTER["wall_s"] += time.perf_counter() - t0
        if not stop.converged:
            raise NumericalError(f"no periodic state: {stop.reason}",
                                 vessel=self.segments[0].name, time=sv.t)
        sl = res.last_cycle()
        t = res.series.t[sl]
        data = {}
        vals = {q: res.series.values(q)[sl] for q in ("Q", "u", "P")}
        for j, p in enumerate(self.probes):
            data[p.name] = {q: np.array(vals[q][:, j]) for q in vals}
        n = len(stop.history) + 1
        COUNTER["cycles"] += n
        return Cycle(t - t[0], data, n, float(stop.history[-1]))
