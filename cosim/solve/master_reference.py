"""The readable twin of the co-simulation master: the lockstep exchange in plain Python.

:class:`PythonMaster` steps a :class:`~cosim.solve.solver.NetworkSolver` with 0-D components
one step at a time, the FMUs called through fmpy, the exchange of :mod:`cosim.numerics.ports`
written out: the vessels' stage(s) (Heun's for order 2), at each port the implicit interface's
trial steps with rollback until the port input settles (``|x_new - x| <= RTOL max(|x|,
scale)``), then the commit step of each component with the input the vessel delivered (``x_1``,
or ``(x_1 + x_2) / 2`` for order 2) and, at a port with a volume output, the conservative
correction of the end cell's area by the volume the component received. A test oracle (the
compiled loop must agree with it to round-off), not a production path: slow.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.model.components.component import Link, Setting
from cosim.numerics import codes
from cosim.numerics import ports as P
from cosim.numerics.ends import commit_end
from cosim.numerics.stepper import evaluate, vessel_ends
from cosim.physics.tube_laws import pressure
from cosim.solve.master import feedthrough


class PythonMaster:
    """The readable twin of the compiled lockstep loop: one step at a time in plain Python,
    the FMUs called through fmpy (:class:`cosim.fmi.instance.FMUInstance`), the same
    exchange as :mod:`cosim.numerics.ports` written out. The vessels' right-hand sides are the
    compiled ones (their own twin is :mod:`cosim.numerics.kinetic_reference`). Slow; a test
    oracle, not a production path.
    """

    def __init__(self, solver):
        self.s = solver
        solver.start_components()
        solver.ports.mode[1] = 1          # the compiled loop leaves the FMUs to this class
        self.ends = solver.coupling.port_ends()

    def _inputs(self, t_n, dt):
        """Non-port inputs of every component for the step from t_n (module doc)."""
        s = self.s
        values = {}
        for comp in s.components:
            vals = {}
            for var, val in comp.inputs.items():
                if isinstance(val, Link):
                    src = next(c for c in s.components if c.name == val.component)
                    vals[var] = src.fmu.get(val.output)
                elif not isinstance(val, (float, Setting)):
                    vals[var] = float(val(np.array([t_n + 0.5 * dt]))[0])
            values[comp.name] = vals
        return values

    def _call(self, kernel, A, Q, tau, t_n, k_values):
        """A compiled phase (evaluate: L(U); vessel_ends: the end states) on (A, Q)."""
        s = self.s
        st, v, where, _ = kernel(A, Q, s.layout, s.ends, k_values, tau, t_n, s.scheme, s.work,
                                 s.ports)
        if st != codes.OK:
            s.raise_failure(st, v, where, math.nan)

    def _evaluate(self, A, Q, tau, t_n, k_values):
        self._call(evaluate, A, Q, tau, t_n, k_values)

    def _end_states(self, A, Q, tau, t_n, k_values):
        self._call(vessel_ends, A, Q, tau, t_n, k_values)

    def _port_input(self, e, kind):
        s = self.s
        a, u = s.endA[e], s.endU[e]
        if kind == codes.END_PORT_P:
            return (1.0 if e % 2 else -1.0) * a * u
        c = s.coupling.end_cell(e)
        return float(pressure(int(s.law[e // 2]), a, s.A0[c], s.K[c], s.P0[c]))

    def _interface(self, comp, A1, Q1, t_n, dt, values, inputs):
        """Trial steps with rollback until the port inputs settle (second stage)."""
        s = self.s
        num = s.ports.end_num
        inst = comp.fmu.instance
        mine = [(e, p) for e, p in self.ends if p.component is comp]
        x = {e: num[e, P.NUM_X1] for e, _ in mine}
        prev = {}
        state = inst.get_state()
        try:
            for _ in range(P.MAX_TRIALS):
                inst.set(inputs[comp.name])
                inst.set({p.input.name: p.in_factor * x[e] for e, p in mine})
                inst.step(dt)
                y = {e: p.out_factor * float(inst.get(p.output.name)[0]) for e, p in mine}
                inst.set_state(state)
                for e, p in mine:
                    if e in prev:
                        dxe = x[e] - prev[e][0]
                        if abs(dxe) > P.SECANT_MIN * max(abs(x[e]), num[e, P.NUM_SCALE]):
                            num[e, P.NUM_S] = (y[e] - prev[e][1]) / dxe
                    s.end_par[e, codes.PAR_A] = y[e]
                    s.end_par[e, codes.PAR_SLOPE] = num[e, P.NUM_S]
                    s.end_par[e, codes.PAR_REF] = x[e]
                self._end_states(A1, Q1, dt, t_n, values)
                settled = True
                for e, p in mine:
                    x_new = self._port_input(e, p.kind)
                    if abs(x_new - x[e]) > P.RTOL * max(abs(x_new), num[e, P.NUM_SCALE]):
                        settled = False
                    prev[e] = (x[e], y[e])
                    x[e] = x_new
                if settled:
                    return
        finally:
            inst.free_state(state)
        raise s.coupling.error(codes.FAIL_COUPLING, mine[0][0] // 2, s.components.index(comp),
                               t_n + dt)

    def step(self):
        """One step of size solver.dt (vessels, then components), as the compiled loop does."""
        s = self.s
        dt = s.dt
        t_n = s.t
        s.fill_series(1)
        inputs = self._inputs(t_n, dt)
        self._evaluate(s.A, s.Q, 0.0, t_n, s.end_series[:, 0])
        qsum = s.endA * s.endU
        A1 = s.A + dt * s.work.dA
        Q1 = s.Q + dt * s.work.dQ
        if s.order == 2:
            if s.interface == "implicit":
                for comp in s.components:
                    self._interface(comp, A1, Q1, t_n, dt, s.end_series[:, 1], inputs)
            self._evaluate(A1, Q1, dt, t_n, s.end_series[:, 1])
            A1 = 0.5 * (s.A + A1 + dt * s.work.dA)
            Q1 = 0.5 * (s.Q + Q1 + dt * s.work.dQ)
            qsum = 0.5 * (qsum + s.endA * s.endU)
        num = s.ports.end_num
        for comp in s.components:
            inst = comp.fmu.instance
            inst.set(inputs[comp.name])
            for e, p in self.ends:
                if p.component is comp:
                    x = num[e, P.NUM_X1] if s.order == 1 else \
                        0.5 * (num[e, P.NUM_X1] + num[e, P.NUM_X2])
                    inst.set({p.input.name: p.in_factor * x})
                    num[e, P.NUM_X_REF] = x
            inst.step(dt)
            for e, p in self.ends:
                if p.component is comp:
                    num[e, P.NUM_Y_REF] = p.out_factor * float(inst.get(p.output.name)[0])
                    if comp.fmu.has_derivatives:
                        num[e, P.NUM_D] = p.in_factor * p.out_factor * feedthrough(comp, p)
                    if p.volume is not None:        # the conservative exchange (ports.py)
                        v = float(inst.get(p.volume.name)[0])
                        moved = (v - num[e, P.NUM_V_PREV]) * p.in_factor * p.out_factor
                        num[e, P.NUM_V_PREV] = v
                        side = 1.0 if e % 2 else -1.0
                        extra = moved - side * qsum[e] * dt
                        qsum[e] += side * extra / dt
                        A1[s.coupling.end_cell(e)] -= extra / s.dx[e // 2]
        s.A[:], s.Q[:] = A1, Q1
        for e in range(len(s.end_kind)):
            commit_end(s.end_kind[e], -1.0 if e % 2 == 0 else 1.0, s.end_par[e], s.end_st[e],
                       qsum[e], dt)
            s.vol[e] += dt * qsum[e]
        s.n += 1
        s.steps_total += 1
