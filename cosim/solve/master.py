"""The co-simulation master: the vessel solver steps FMU components in lockstep.

The 1-D solver is the master. Each communication step is one vessel step; inside the compiled
loop (:func:`cosim.numerics.stepper.advance`) the vessel ends exchange with the components
without lag and the components step after the vessels, through the FMUs' own C functions
(:mod:`cosim.numerics.ports`, :mod:`cosim.numerics.fmi_calls`). This module is the Python side
of that loop:

* :func:`start_components` -- instantiate (or reset) and initialize every component at the
  solver's current state, with the initial states of the warm start, and pack the
  :class:`~cosim.numerics.ports.PortData` of the compiled loop;
* :func:`snapshot_components` / :func:`restore_components` -- FMU states at the start of a
  chunk, so that a redone chunk (CFL or positivity retry) never steps an FMU twice; an FMU
  that cannot save its state is never asked to, and a redo is then refused;
* :func:`fill_input_series` -- waveform inputs of the components at the step midpoints;
* :func:`component_error` -- an FMU failure as an error naming the FMU, the call, the time and
  the FMU's log; :func:`component_counters` -- calls, steps, trials, rollbacks, iterations;
* :class:`PythonMaster` -- the readable twin of the compiled exchange: the same lockstep loop in
  plain Python with fmpy's calls, used as the test oracle.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from cosim.model.components.component import Link, Setting
from cosim.core.errors import InputError, NumericalError
from cosim.fmi.instance import FMUError
from cosim.numerics import codes
from cosim.numerics import ports as P
from cosim.numerics.fmi_calls import fmi_get_state, fmi_set_state


class ComponentError(NumericalError):
    """An FMU returned Discard, Error or Fatal, or its interface solve did not converge."""


def _port_ends(solver):
    """[(end index, Port)] in end order."""
    return [(e, c) for e, c in sorted(solver.conditions.items())
            if c.kind in (codes.END_PORT_P, codes.END_PORT_Q)]


def _end_cell(solver, e):
    i, side = divmod(e, 2)
    return int(solver.off[i]) if side == 0 else int(solver.off[i + 1]) - 1


def _port_scale(solver, e, kind):
    """The scale of a port's input: the end's characteristic flow A0 c0 [m^3/s], or its
    characteristic pressure rho c0^2 [Pa]."""
    from cosim.physics.tube_laws import wave_speed2
    i = e // 2
    c = _end_cell(solver, e)
    c0 = math.sqrt(wave_speed2(int(solver.law[i]), solver.A0[c], solver.A0[c], solver.K[c],
                               solver.blood.rho))
    if kind == codes.END_PORT_P:
        return float(solver.A0[c] * c0)
    return float(solver.blood.rho * c0 * c0)


def _port_initial_input(solver, e, kind):
    """The port's input in the current state of the end cell (flow into the component, or the
    pressure): the value the FMU is initialized with."""
    from cosim.physics.tube_laws import pressure
    i, side = divmod(e, 2)
    c = _end_cell(solver, e)
    if kind == codes.END_PORT_P:
        return float((1.0 if side else -1.0) * solver.Q[c])
    return float(pressure(int(solver.law[i]), solver.A[c], solver.A0[c], solver.K[c],
                          solver.P0[c]))


def check_interface(solver) -> str:
    """The interface mode the components allow; an implicit one needs FMU-state rollback and
    variable communication steps."""
    if solver.interface == "implicit":
        missing = [f"{c.name} ({c.fmu.path.name})" for c in solver.components
                   if not (c.fmu.can_state and c.fmu.variable_step)]
        if missing:
            raise InputError(
                "the implicit interface needs FMUs that can get and set their state and take "
                "variable communication steps; these cannot: " + ", ".join(missing),
                key="numerics.interface", value="implicit",
                allowed="such FMUs, or interface: lagged (an explicit exchange that needs "
                        "neither: first order in dt, the component's feedthrough measured "
                        "once at the start)")
    return solver.interface


def start_components(solver, should_stop=None) -> bool:
    """Start every component at the solver's time and pack the ports (see the module doc).
    ``should_stop()`` is asked before each component: a non-empty answer (a signal) stops the
    start-up there and returns False (the components are started again by the next call)."""
    check_interface(solver)
    comps = solver.components
    names = {c.name: k for k, c in enumerate(comps)}
    ends = _port_ends(solver)
    t0 = solver.t
    started = {}
    for comp in comps:
        if should_stop is not None and should_stop():
            return False
        inputs = {}
        for var, val in comp.inputs.items():
            if isinstance(val, float):
                inputs[var] = val
            elif isinstance(val, Setting):
                inputs[var] = val.value
            elif isinstance(val, Link):
                if val.component not in names:
                    raise InputError(f"component {comp.name!r}: input {var!r} comes from an "
                                     f"unknown component {val.component!r}",
                                     source=comp.fmu.source, key=f"{comp.key}.inputs.{var}",
                                     allowed=", ".join(names))
                src = comps[names[val.component]]
                src.fmu.variable(val.output, causality="output",
                                 key=f"{comp.key}.inputs.{var}")
                inputs[var] = src.fmu.variables[val.output].start or 0.0
            else:
                inputs[var] = float(val(np.array([t0]))[0])
        for e, port in ends:
            if port.component is comp:
                inputs[port.input.name] = port.in_factor * _port_initial_input(solver, e,
                                                                                port.kind)
        comp.fmu.start(t0, inputs, comp.initial_parameters)
        started[comp.name] = inputs
    ne = 2 * len(solver.names)
    nc = len(comps)
    end_comp = np.full(ne, -1, dtype=np.int64)
    end_vr = np.full((ne, 3), -1, dtype=np.int64)
    end_num = np.zeros((ne, P.NUM_SIZE))
    comp_ptr = np.zeros(nc + 1, dtype=np.int64)
    comp_end = []
    for k, comp in enumerate(comps):
        for e, port in ends:
            if port.component is comp:
                end_comp[e] = k
                end_vr[e] = (port.input.vr, port.output.vr,
                             -1 if port.volume is None else port.volume.vr)
                comp_end.append(e)
        comp_ptr[k + 1] = len(comp_end)
    version = np.zeros(nc, dtype=np.int64)
    fn = np.zeros((nc, 6), dtype=np.int64)
    inst = np.zeros(nc, dtype=np.int64)
    deriv = np.zeros(nc, dtype=np.int64)
    for k, comp in enumerate(comps):
        version[k], fn[k], inst[k] = comp.fmu.addresses()
        deriv[k] = comp.fmu.has_derivatives
    in_comp, in_vr, in_src, rows = [], [], [], []
    for k, comp in enumerate(comps):
        for var, val in comp.inputs.items():
            if isinstance(val, (float, Setting)):
                continue   # constant: set at initialization, kept by the FMU
            in_comp.append(k)
            in_vr.append(comp.fmu.variables[var].vr)
            if isinstance(val, Link):
                src = comps[names[val.component]]
                in_src.append((names[val.component], src.fmu.variables[val.output].vr))
            else:
                in_src.append((-1, len(rows)))
                rows.append(val)
    solver._input_waveforms = rows
    recorded = [(k, v) for k, comp in enumerate(comps) for v in comp.fmu.variables.values()
                if v.causality in ("input", "output") and v.type in ("Real", "Float64")]
    solver.component_vars = [(k, v.name) for k, v in recorded]
    solver.component_variables = [f"{comps[k].name}.{v.name}" for k, v in recorded]
    ports = P.PortData(
        end_comp, end_vr, end_num, comp_ptr, np.array(comp_end, dtype=np.int64), version, fn,
        inst, np.zeros((nc, 2), dtype=np.int64), deriv, np.zeros((nc, 8)),
        np.zeros((nc, P.CNT_SIZE), dtype=np.int64), np.array(in_comp, dtype=np.int64),
        np.array(in_vr, dtype=np.int64), np.array(in_src, dtype=np.int64).reshape(-1, 2),
        np.zeros((max(len(rows), 1), 1)), np.zeros(len(in_comp)),
        np.array([P.MODE_LAGGED if solver.interface == "lagged" else P.MODE_IMPLICIT, 0],
                 dtype=np.int64), np.zeros(4, dtype=np.int64),
        np.array([k for k, _ in recorded], dtype=np.int64),
        np.array([v.vr for _, v in recorded], dtype=np.int64))
    for e, port in ends:
        comp = port.component
        num = end_num[e]
        num[P.NUM_IN_F], num[P.NUM_OUT_F] = port.in_factor, port.out_factor
        if port.volume is not None:
            num[P.NUM_V_PREV] = comp.fmu.get(port.volume.name)
        num[P.NUM_X_REF] = port.in_factor * comp.fmu.get(port.input.name)
        num[P.NUM_Y_REF] = port.out_factor * comp.fmu.get(port.output.name)
        num[P.NUM_D] = port.in_factor * port.out_factor * feedthrough(
            comp, port, restart=(t0, started[comp.name], solver.dt))
        num[P.NUM_S] = num[P.NUM_D]
        num[P.NUM_SCALE] = _port_scale(solver, e, port.kind)
    solver.ports = ports
    for e, port in ends:
        solver.end_par[e] = 0.0
    return True


def feedthrough(comp, port, h: float = 1e-9, restart=None) -> float:
    """d(output)/d(input) of a port in the component's current state: the FMU's directional
    derivative; for FMUs without one, a secant over two trial steps of ``h`` seconds with
    rollback; for FMUs that cannot roll back, the same secant measured once at the start by
    restarting the FMU (``restart = (t0, inputs, dt)``: see :func:`_restarted_feedthrough`),
    else 0."""
    inst = comp.fmu.instance
    if comp.fmu.has_derivatives:
        return float(inst.directional([port.output.name], [port.input.name], [1.0])[0])
    if not (comp.fmu.can_state and comp.fmu.variable_step):
        return 0.0 if restart is None else _restarted_feedthrough(comp, port, *restart)
    x0 = inst.get(port.input.name)[0]
    dx = _secant_dx(port, x0)
    ys = []
    state = inst.get_state()
    try:
        for x in (x0, x0 + dx):
            inst.set({port.input.name: x})
            inst.step(h)
            ys.append(inst.get(port.output.name)[0])
            inst.set_state(state)
    finally:
        inst.free_state(state)
    inst.set({port.input.name: x0})
    return float((ys[1] - ys[0]) / dx)


def _secant_dx(port, x0):
    return 1e-6 * max(abs(x0), 1e-6 if port.kind == codes.END_PORT_P else 1.0)


def _restarted_feedthrough(comp, port, t0, inputs, dt) -> float:
    """The feedthrough of an FMU that cannot save its state, measured at the start: initialize
    it with the port input ``x0`` and with ``x0 + dx``, step each once, and take the secant
    ``(y1 - y0) / dx`` of the port output; then initialize it again with ``inputs`` (FMI's
    reset: no FMU state is saved or restored). The trial step is 1 ns if the FMU takes variable
    communication steps, else the run's step ``dt`` (for an RCR: ``R_p + R_d (1 - exp(-dt /
    (R_d C)))``, R_p to O(dt)). It makes the lagged exchange's affine response
    ``y = y_n + D (x - x_n)`` (:mod:`cosim.numerics.ports`) see the component's direct
    feedthrough."""
    h = 1e-9 if comp.fmu.variable_step else float(dt)
    x0 = float(inputs[port.input.name])
    dx = _secant_dx(port, x0)
    ys = []
    try:
        for x in (x0, x0 + dx):
            comp.fmu.start(t0, {**inputs, port.input.name: x}, comp.initial_parameters)
            try:
                comp.fmu.instance.step(h)
            except FMUError as err:
                raise InputError(f"component {comp.name!r} ({comp.fmu.path.name}): the trial "
                                 f"step that measures its feedthrough failed: {err}",
                                 source=comp.fmu.source, key=comp.key) from None
            ys.append(comp.fmu.get(port.output.name))
    finally:
        comp.fmu.start(t0, inputs, comp.initial_parameters)
    return float((ys[1] - ys[0]) / dx)


def fill_input_series(solver, m: int):
    """Waveform inputs of the components at the midpoints of the chunk's m steps."""
    rows = getattr(solver, "_input_waveforms", [])
    if not rows:
        return
    ports = solver.ports
    if ports.in_series.shape[1] < m:
        ports = ports._replace(in_series=np.zeros((len(rows), m)))
        solver.ports = ports
    times = solver.t_start + (solver.n + np.arange(m) + 0.5) * solver.dt
    for r, w in enumerate(rows):
        ports.in_series[r, :m] = w(times)


@dataclass
class ComponentSnapshot:
    end_num: np.ndarray
    steps: np.ndarray
    time: float
    saved: list             # indices of the components whose FMU state was saved


def snapshot_components(solver) -> ComponentSnapshot:
    """Save the FMU state of every component that can save it (into its chunk-snapshot
    handle). An FMU that declares ``canGetAndSetFMUstate="false"`` is never asked: a redo of
    the chunk is then refused by :func:`restore_components`."""
    ports = solver.ports
    saved = []
    for c, comp in enumerate(solver.components):
        if not comp.fmu.can_state:
            continue
        st = fmi_get_state(int(ports.comp_version[c]), ports.comp_fn[c],
                           int(ports.comp_inst[c]), ports.comp_state[c, 1:2])
        _check(solver, c, st, "get FMU state")
        saved.append(c)
    return ComponentSnapshot(ports.end_num.copy(), ports.comp_count[:, P.CNT_STEPS].copy(),
                             float(solver.t), saved)


def restore_components(solver, snap: ComponentSnapshot):
    """Put every component back in the state of :func:`snapshot_components`. If one of them
    cannot save its state, the chunk cannot be redone without stepping that FMU twice over the
    same interval: refused with an error naming the component (nothing is restored)."""
    stateless = [comp for comp in solver.components if not comp.fmu.can_state]
    if stateless:
        names = ", ".join(f"{c.name!r} ({c.fmu.path.name})" for c in stateless)
        cause = sys.exc_info()[1]       # the error that asks for the redo, if one is handled
        why = (f" ({cause})" if cause is not None else
               " (the automatic step broke the CFL limit, or the second-order scheme lost "
               "positivity)")
        raise ComponentError(
            f"the chunk of steps from t = {snap.time:.6g} s must be redone with a smaller "
            f"step{why}, but component {names} cannot save and restore its FMU state "
            f"(canGetAndSetFMUstate=\"false\"), so cosim will not step it twice over the same "
            f"interval", vessel=solver.names[0], time=snap.time,
            hint="give a fixed step below the admissible one (numerics.dt, a whole fraction "
                 "of run.sample_interval; cosim checks it at every step) or a lower "
                 "numerics.cfl, so that no chunk is redone")
    ports = solver.ports
    for c in snap.saved:
        st = fmi_set_state(int(ports.comp_version[c]), ports.comp_fn[c],
                           int(ports.comp_inst[c]), int(ports.comp_state[c, 1]))
        _check(solver, c, st, "set FMU state")
        ports.comp_count[c, P.CNT_ROLLBACKS] += 1
    ports.end_num[:] = snap.end_num
    ports.comp_count[:, P.CNT_STEPS] = snap.steps


def _check(solver, c, status, call):
    if status >= 2:
        comp = solver.components[c]
        raise ComponentError(
            f"FMU call '{call}' of component {comp.name!r} ({comp.fmu.path.name}) returned "
            f"{_STATUS[status]}", vessel=solver.names[0], time=solver.t,
            hint=f"FMU log: {comp.fmu.log_tail()}")


_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


def component_error(solver, status, v, c, t_fail) -> ComponentError:
    """The error for a FAIL_FMU or FAIL_COUPLING status of the compiled loop."""
    comp = solver.components[c]
    what = f"component {comp.name!r} ({comp.fmu.model_name}, {comp.fmu.path.name})"
    if status == codes.FAIL_FMU:
        call = P.CALL_NAMES[int(solver.ports.fail[1])]
        st = int(solver.ports.fail[2])
        return ComponentError(
            f"FMU call '{call}' of {what} returned {_STATUS[st] if 0 <= st < 6 else st}",
            vessel=solver.names[v], time=t_fail, hint=f"FMU log: {comp.fmu.log_tail()}")
    return ComponentError(
        f"the interface solve with {what} did not converge in {P.MAX_TRIALS} trial steps",
        vessel=solver.names[v], time=t_fail,
        hint="the component's response to its input may be discontinuous; try "
             "interface: lagged")


def component_counters(solver) -> dict:
    """Per component: FMI calls, kept steps, trial steps, rollbacks, interface iterations."""
    ports = solver.ports
    out = {}
    for c, comp in enumerate(solver.components):
        cnt = ports.comp_count[c] if ports.comp_count.shape[0] > c else np.zeros(P.CNT_SIZE)
        out[comp.name] = {
            "model": comp.fmu.model_name, "fmu": comp.fmu.path.name,
            "fmi_version": comp.fmu.md.fmiVersion, "interface": solver.interface,
            "fmi_calls": int(cnt[P.CNT_CALLS]), "steps": int(cnt[P.CNT_STEPS]),
            "trial_steps": int(cnt[P.CNT_TRIALS]), "rollbacks": int(cnt[P.CNT_ROLLBACKS]),
            "interface_iterations": int(cnt[P.CNT_ITER]),
            "interface_max_iterations": int(cnt[P.CNT_MAX_ITER]),
        }
    return out


class ComponentSeries:
    """Growable samples of the components' inputs and outputs: times and (samples, variables),
    the variables named ``<component>.<variable>`` (``solver.component_variables``)."""

    def __init__(self, names: list[str], capacity: int = 1024):
        self.names = list(names)
        self.n = 0
        self._t = np.empty(capacity)
        self._v = np.empty((capacity, len(self.names)))

    def append(self, t: float, values: np.ndarray):
        if self.n == self._t.shape[0]:
            self._t = np.resize(self._t, 2 * self.n)
            self._v = np.concatenate((self._v, np.empty_like(self._v)), axis=0)
        self._t[self.n] = t
        self._v[self.n] = values
        self.n += 1

    @property
    def t(self) -> np.ndarray:
        return self._t[:self.n]

    def values(self, name: str) -> np.ndarray:
        return self._v[:self.n, self.names.index(name)]


def sample_components_now(solver) -> np.ndarray:
    """The recorded component variables in the current state (through fmpy)."""
    solver.start_components()
    out = np.empty(len(solver.ports.probe_comp))
    for q, (c, name) in enumerate(solver.component_vars):
        out[q] = solver.components[c].fmu.get(name)
    return out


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
        self.ends = _port_ends(solver)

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
            s._raise(st, v, where, math.nan)

    def _evaluate(self, A, Q, tau, t_n, k_values):
        from cosim.numerics.stepper import evaluate
        self._call(evaluate, A, Q, tau, t_n, k_values)

    def _end_states(self, A, Q, tau, t_n, k_values):
        from cosim.numerics.stepper import vessel_ends
        self._call(vessel_ends, A, Q, tau, t_n, k_values)

    def _port_input(self, e, kind):
        from cosim.physics.tube_laws import pressure
        s = self.s
        a, u = s.endA[e], s.endU[e]
        if kind == codes.END_PORT_P:
            return (1.0 if e % 2 else -1.0) * a * u
        c = _end_cell(s, e)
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
        raise component_error(s, codes.FAIL_COUPLING, mine[0][0] // 2,
                              s.components.index(comp), t_n + dt)

    def step(self):
        """One step of size solver.dt (vessels, then components), as the compiled loop does."""
        from cosim.numerics.ends import commit_end
        s = self.s
        dt = s.dt
        t_n = s.t
        s._fill_series(1)
        inputs = self._inputs(t_n, dt)
        self._evaluate(s.A, s.Q, 0.0, t_n, s._series[:, 0])
        qsum = s.endA * s.endU
        A1 = s.A + dt * s._dA
        Q1 = s.Q + dt * s._dQ
        if s.order == 2:
            if s.interface == "implicit":
                for comp in s.components:
                    self._interface(comp, A1, Q1, t_n, dt, s._series[:, 1], inputs)
            self._evaluate(A1, Q1, dt, t_n, s._series[:, 1])
            A1 = 0.5 * (s.A + A1 + dt * s._dA)
            Q1 = 0.5 * (s.Q + Q1 + dt * s._dQ)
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
                        A1[_end_cell(s, e)] -= extra / s.dx[e // 2]
        s.A[:], s.Q[:] = A1, Q1
        for e in range(len(s.end_kind)):
            commit_end(s.end_kind[e], -1.0 if e % 2 == 0 else 1.0, s.end_par[e], s.end_st[e],
                       qsum[e], dt)
            s.vol[e] += dt * qsum[e]
        s.n += 1
        s.steps_total += 1
