"""The interface between vessel ends and 0-D components (FMUs), compiled: the lockstep exchange.

A *port* joins a vessel end to one input and one output of a component: either the vessel gives
the flow into the component and receives the pressure (``PORT_P``, an RCR terminal), or it gives
the pressure and receives the flow (``PORT_Q``, the liver's hepatic-artery side). The end's
condition is the component's response ``y(x)`` (``x`` the input, ``y`` the output), written as
the affine model ``y = a + s (x - x_ref)`` that the end-state Newton of
:mod:`cosim.numerics.ends` solves together with the outgoing characteristic.

Communication step = vessel step. Over the step ``t_n -> t_{n+1}`` the component's inputs are
held constant (FMI co-simulation), and the exchange mirrors the native RCR of
:mod:`cosim.numerics.ends` exactly:

* **stage at** ``t_n`` (the first stage of a step, and sampling): the response of the component
  in its current state, ``y = y_n + D (x - x_n)``, where ``(x_n, y_n)`` are the input and output at
  the last communication point and ``D = dy/dx`` its direct feedthrough (the FMU's directional
  derivative; for an RCR ``D = R_p``). No FMU call.
* **stage at** ``t_{n+1}`` (Heun's second stage): the response after a step with the input held,
  ``y = Y(x)``, found by trial steps with rollback: save the FMU state, set ``x_k``, step, read
  ``y_k``, restore the state; solve the end with ``y = y_k + s_k (x - x_k)``, where ``s_k`` is the
  secant slope of the last two trials (the previous step's slope on the first trial); repeat until
  the input changes by less than ``RTOL`` of its scale. For a component linear in its input (RCR,
  resistance, liver) the second trial reproduces the first's answer to round-off. Such a
  response is then recognised as affine (the secant slope repeated to ``AFFINE_RTOL`` on
  ``AFFINE_STEPS`` steps) and one trial per step is enough: the affine model through one trial
  point with the exact slope is exact. The slope is verified again with a second trial every
  ``AFFINE_RECHECK`` steps, and any change returns the component to full iteration.
* **commit**: the component steps from ``t_n`` with the input that the vessel actually delivered
  over the step (``x_1`` for order 1, ``(x_1 + x_2) / 2`` for Heun's order 2). For a flow port
  this is the face flow through the end, so the volume that left the vessel is the volume the
  component received (conservation to round-off). Its outputs and feedthrough ``D`` become the
  next step's reference. ``D`` is read again after every step until it has repeated to
  ``AFFINE_RTOL`` on ``AFFINE_STEPS`` reads (a linear component: it is a constant); from then
  on it is read every ``AFFINE_RECHECK`` steps only, and any change returns to every step.

FMI calls per step and component with one port, once the response is affine: get state, set,
doStep, get, set state (the trial), set, doStep, get (the commit); 8, or 9 when ``D`` is read.

*Lagged* (explicit) exchange, for FMUs that cannot save their state: both stages see the
response at the last communication point, ``y = y_n + D (x - x_n)``, and only the commit steps
the FMU (no trial, no rollback). What is lagged is the component's state over the step (for an
RCR: the capacitor pressure), not its direct feedthrough: the end still solves the algebraic
loop with ``D`` (for FMUs without directional derivatives, a secant measured once at the start,
:func:`cosim.solve.master.feedthrough`). First order in the step. The textbook Jacobi exchange
``y = y_n`` (slope 0) is not: it lags the feedthrough too, an explicit coupling of the vessel's
characteristic with ``R_p`` whose error does not shrink with ``dt`` (on the shipped CCA
scenario it swings the outlet pressure by twice the pulse pressure).

Inputs of a component that are not ports take a waveform (its value at the step's midpoint
``t_n + dt/2``) or another component's output at ``t_n`` (Jacobi), set before every step.

The data of all ports and components travel as one :class:`PortData` named tuple.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cosim.core.jit import njit
from cosim.numerics.codes import (
    END_PORT_P, FAIL_COUPLING, FAIL_FMU, FAIL_NEWTON, OK, PAR_A, PAR_REF, PAR_SLOPE,
)
from cosim.numerics.ends import end_state
from cosim.numerics.fmi_calls import (
    fmi_derivative, fmi_get, fmi_get_state, fmi_set, fmi_set_state, fmi_step,
)
from cosim.physics.tube_laws import pressure

# interface numbers of a port end (rows of PortData.end_num)
NUM_X_REF = 0      # input at the last communication point
NUM_Y_REF = 1      # output at the last communication point
NUM_D = 2          # direct feedthrough dy/dx at the last communication point
NUM_S = 3          # secant slope of the stepped response Y(x) (kept from step to step)
NUM_X1 = 4         # input of the first stage of the current step
NUM_X2 = 5         # input of the second stage of the current step
NUM_SCALE = 6      # scale of the input (convergence test)
NUM_X_TRIAL = 7    # input of the current trial
NUM_X_PREV = 8     # input of the previous trial
NUM_Y_PREV = 9     # output of the previous trial
NUM_Y_TRIAL = 10   # output of the current trial (or of the commit step)
NUM_SETTLED = 11   # consecutive steps whose secant slope repeated the previous one
NUM_DT = 12        # the step size the slope NUM_S belongs to
NUM_D_SAME = 13    # consecutive reads of the feedthrough that repeated the previous one
NUM_IN_F = 14      # factor from the port input to the FMU's input variable (-1: an FMU flow
                   # positive out of the component, see Port.flow_direction; else 1)
NUM_OUT_F = 15     # factor from the FMU's output variable to the port output (likewise)
NUM_V_PREV = 16    # the FMU's port volume (its integral of the port flow) at the last commit
NUM_MOVED = 17     # volume the component took in through the port over the last commit [m^3]
NUM_SIZE = 18

# counters of a component (rows of PortData.comp_count)
CNT_CALLS = 0      # FMI calls
CNT_STEPS = 1      # doStep calls that were kept (communication steps)
CNT_TRIALS = 2     # trial doStep calls (rolled back)
CNT_ROLLBACKS = 3  # FMU-state restores after a trial
CNT_ITER = 4       # interface iterations, all steps
CNT_MAX_ITER = 5   # most interface iterations in one step
CNT_SIZE = 6

# FMI calls, for error messages (PortData.fail[1])
CALL_SET, CALL_GET, CALL_STEP, CALL_GET_STATE, CALL_SET_STATE, CALL_DERIV = range(6)
CALL_NAMES = ("set input", "get output", "doStep", "get FMU state", "set FMU state",
              "directional derivative")

MODE_IMPLICIT = 0
MODE_LAGGED = 1

RTOL = 1e-10        # interface convergence: |x_{k+1} - x_k| <= RTOL * scale
MAX_TRIALS = 30
SECANT_MIN = 1e-7   # relative input change below which the slope is not re-estimated
AFFINE_RTOL = 1e-9  # a secant slope that repeats to this relative tolerance ...
AFFINE_STEPS = 4    # ... on this many consecutive steps marks the response as affine
AFFINE_RECHECK = 32  # an affine response is verified again (a second trial) every 32 steps


class PortData(NamedTuple):
    """Ports and components, packed for the compiled loop (one field each; sizes: ``ne`` vessel
    ends, ``nc`` components, ``np_`` port ends, ``ni`` non-port inputs, ``m`` steps of a chunk).

    end_comp      int64[ne]           component of the port at each vessel end (-1: none)
    end_vr        int64[ne, 3]        (input, output, volume) value references of the port; the
                                      volume (-1: none) is the FMU's integral of the port flow
    end_num       float64[ne, NUM_SIZE]  interface numbers (NUM_*)
    comp_ptr      int64[nc + 1]       the port ends of component c: comp_end[comp_ptr[c]:comp_ptr[c+1]]
    comp_end      int64[np_]
    comp_version  int64[nc]           2 or 3 (FMI version)
    comp_fn       int64[nc, 6]        FMI function addresses (slots cosim.fmi.functions.FN_*)
    comp_inst     int64[nc]           instance pointers
    comp_state    int64[nc, 2]        FMU-state handles: 0 trial rollback, 1 chunk snapshot
    comp_deriv    int64[nc]           1 if the FMU provides directional derivatives
    comp_scratch  float64[nc, 8]      work space of the FMI calls
    comp_count    int64[nc, CNT_SIZE] counters (CNT_*)
    in_comp       int64[ni]           component of each non-port input
    in_vr         int64[ni]           its value reference
    in_src        int64[ni, 2]        (-1, row): waveform row of in_series; (c, vr): output vr of c
    in_series     float64[rows, m]    waveform values at the step midpoints of the chunk
    in_value      float64[ni]         the values set during the current step
    mode          int64[2]            [0]: MODE_IMPLICIT or MODE_LAGGED; [1]: 1 if the FMUs are
                                      driven from Python (the readable twin), 0 if from here
    fail          int64[4]            component, call (CALL_*), FMI status of a failed call, and
                                      the vessel end of a failed interface Newton solve
    probe_comp    int64[nq]           recorded variables (component inputs and outputs) at each
    probe_vr      int64[nq]           sample: component and value reference
    """

    end_comp: np.ndarray
    end_vr: np.ndarray
    end_num: np.ndarray
    comp_ptr: np.ndarray
    comp_end: np.ndarray
    comp_version: np.ndarray
    comp_fn: np.ndarray
    comp_inst: np.ndarray
    comp_state: np.ndarray
    comp_deriv: np.ndarray
    comp_scratch: np.ndarray
    comp_count: np.ndarray
    in_comp: np.ndarray
    in_vr: np.ndarray
    in_src: np.ndarray
    in_series: np.ndarray
    in_value: np.ndarray
    mode: np.ndarray
    fail: np.ndarray
    probe_comp: np.ndarray
    probe_vr: np.ndarray


def empty_ports(n_ends: int) -> PortData:
    """Port data of a network without components."""
    i64, f64 = np.int64, np.float64
    return PortData(
        np.full(n_ends, -1, dtype=i64), np.full((n_ends, 3), -1, dtype=i64),
        np.zeros((n_ends, NUM_SIZE), dtype=f64), np.zeros(1, dtype=i64), np.zeros(0, dtype=i64),
        np.zeros(0, dtype=i64), np.zeros((0, 6), dtype=i64), np.zeros(0, dtype=i64),
        np.zeros((0, 2), dtype=i64), np.zeros(0, dtype=i64), np.zeros((0, 8), dtype=f64),
        np.zeros((0, CNT_SIZE), dtype=i64), np.zeros(0, dtype=i64), np.zeros(0, dtype=i64),
        np.zeros((0, 2), dtype=i64), np.zeros((0, 1), dtype=f64), np.zeros(0, dtype=f64),
        np.zeros(2, dtype=i64), np.zeros(4, dtype=i64), np.zeros(0, dtype=i64),
        np.zeros(0, dtype=i64))


@njit(cache=True)
def port_input(kind, side, a, u, law, A0, K, P0):
    """The component's input at a port from the end state (A*, u*): the flow into the
    component [m^3/s] (PORT_P) or the pressure [Pa] (PORT_Q)."""
    if kind == END_PORT_P:
        return side * a * u
    return pressure(law, a, A0, K, P0)


@njit(cache=True)
def current_response(ports, e, par, lagged):
    """Write the response at the last communication point, y = y_n + D (x - x_n), into the
    end's parameter row (the same in both modes: ``lagged`` only says which stage may call it,
    see the module doc)."""
    num = ports.end_num[e]
    par[PAR_A] = num[NUM_Y_REF]
    par[PAR_REF] = num[NUM_X_REF]
    par[PAR_SLOPE] = num[NUM_D]


@njit(cache=True)
def _failed(ports, c, call, status):
    ports.fail[0] = c
    ports.fail[1] = call
    ports.fail[2] = status
    return FAIL_FMU


@njit(cache=True)
def gather_inputs(ports, k):
    """Values of the non-port inputs for step k of the chunk: waveforms at the step midpoint,
    other components' outputs at t_n. Returns the status."""
    for j in range(ports.in_comp.shape[0]):
        src = ports.in_src[j, 0]
        if src < 0:
            ports.in_value[j] = ports.in_series[ports.in_src[j, 1], k]
        else:
            st, y = fmi_get(ports.comp_version[src], ports.comp_fn[src], ports.comp_inst[src],
                            ports.in_src[j, 1], ports.comp_scratch[src])
            ports.comp_count[src, CNT_CALLS] += 1
            if st >= 2:
                return _failed(ports, src, CALL_GET, st)
            ports.in_value[j] = y
    return OK


@njit(cache=True)
def _step_with(ports, c, t, dt, which):
    """Set component c's inputs (ports: end_num[:, which]) and step it from t by dt; read the
    port outputs into end_num[:, NUM_Y_TRIAL]. Returns the status."""
    ver = ports.comp_version[c]
    fn = ports.comp_fn[c]
    inst = ports.comp_inst[c]
    sc = ports.comp_scratch[c]
    cnt = ports.comp_count[c]
    for j in range(ports.in_comp.shape[0]):
        if ports.in_comp[j] == c:
            st = fmi_set(ver, fn, inst, ports.in_vr[j], ports.in_value[j], sc)
            cnt[CNT_CALLS] += 1
            if st >= 2:
                return _failed(ports, c, CALL_SET, st)
    for p in range(ports.comp_ptr[c], ports.comp_ptr[c + 1]):
        e = ports.comp_end[p]
        st = fmi_set(ver, fn, inst, ports.end_vr[e, 0],
                     ports.end_num[e, which] * ports.end_num[e, NUM_IN_F], sc)
        cnt[CNT_CALLS] += 1
        if st >= 2:
            return _failed(ports, c, CALL_SET, st)
    st = fmi_step(ver, fn, inst, t, dt, sc)
    cnt[CNT_CALLS] += 1
    if st >= 2:
        return _failed(ports, c, CALL_STEP, st)
    for p in range(ports.comp_ptr[c], ports.comp_ptr[c + 1]):
        e = ports.comp_end[p]
        st, y = fmi_get(ver, fn, inst, ports.end_vr[e, 1], sc)
        cnt[CNT_CALLS] += 1
        if st >= 2:
            return _failed(ports, c, CALL_GET, st)
        ports.end_num[e, NUM_Y_TRIAL] = y * ports.end_num[e, NUM_OUT_F]
    return OK


@njit(cache=True)
def solve_interface(c, ports, t, dt, off, law, A0, K, P0, rho, end_kind, end_par, end_st,
                    eA, eU, endA, endU):
    """Second-stage interface solve of component c (see the module doc): trial steps from t
    over dt with rollback until the port inputs settle. Sets the end states of c's ports.
    Returns (status, iterations)."""
    ver = ports.comp_version[c]
    fn = ports.comp_fn[c]
    inst = ports.comp_inst[c]
    cnt = ports.comp_count[c]
    st = fmi_get_state(ver, fn, inst, ports.comp_state[c, 0:1])
    cnt[CNT_CALLS] += 1
    if st >= 2:
        return _failed(ports, c, CALL_GET_STATE, st), 0
    p0 = ports.comp_ptr[c]
    p1 = ports.comp_ptr[c + 1]
    for p in range(p0, p1):
        num = ports.end_num[ports.comp_end[p]]
        num[NUM_X_TRIAL] = num[NUM_X1]
    affine = cnt[CNT_STEPS] % AFFINE_RECHECK != 0
    for p in range(p0, p1):
        num = ports.end_num[ports.comp_end[p]]
        if num[NUM_DT] != dt:       # the stepped response, and so its slope, depend on dt
            num[NUM_DT] = dt
            num[NUM_SETTLED] = 0
        if num[NUM_SETTLED] < AFFINE_STEPS:
            affine = False
    for it in range(1, MAX_TRIALS + 1):
        st = _step_with(ports, c, t, dt, NUM_X_TRIAL)
        cnt[CNT_TRIALS] += 1
        if st != OK:
            return st, it
        st = fmi_set_state(ver, fn, inst, ports.comp_state[c, 0])
        cnt[CNT_CALLS] += 1
        cnt[CNT_ROLLBACKS] += 1
        if st >= 2:
            return _failed(ports, c, CALL_SET_STATE, st), it
        settled = True
        for p in range(p0, p1):
            e = ports.comp_end[p]
            num = ports.end_num[e]
            x = num[NUM_X_TRIAL]
            y = num[NUM_Y_TRIAL]
            scale = num[NUM_SCALE]
            if it > 1:
                dx = x - num[NUM_X_PREV]
                if abs(dx) > SECANT_MIN * max(abs(x), scale):
                    slope = (y - num[NUM_Y_PREV]) / dx
                    if it == 2:
                        if abs(slope - num[NUM_S]) <= AFFINE_RTOL * abs(num[NUM_S]):
                            num[NUM_SETTLED] += 1
                        else:
                            num[NUM_SETTLED] = 0
                    num[NUM_S] = slope
            end_par[e, PAR_A] = y
            end_par[e, PAR_SLOPE] = num[NUM_S]
            end_par[e, PAR_REF] = x
            v = e // 2
            side = -1.0 if e % 2 == 0 else 1.0
            i = off[v] if e % 2 == 0 else off[v + 1] - 1
            a, u, _, ok = end_state(end_kind[e], side, eA[e], eU[e], law[v], A0[i], K[i], P0[i],
                                    rho, end_par[e], end_st[e], 0.0, dt)
            if not ok:
                ports.fail[0] = c
                ports.fail[3] = e
                return FAIL_NEWTON, it
            endA[e] = a
            endU[e] = u
            x_new = port_input(end_kind[e], side, a, u, law[v], A0[i], K[i], P0[i])
            if abs(x_new - x) > RTOL * max(abs(x_new), scale):
                settled = False
            num[NUM_X_PREV] = x
            num[NUM_Y_PREV] = y
            num[NUM_X_TRIAL] = x_new
            num[NUM_X2] = x_new
        if settled or affine:
            return OK, it
    return FAIL_COUPLING, MAX_TRIALS


@njit(cache=True)
def commit_components(ports, t, dt, order):
    """Step every component from t by dt with the inputs its ports delivered over the step
    (x_1, or (x_1 + x_2)/2 for order 2); the outputs and the feedthrough become the reference
    of the next step. Returns the status."""
    for c in range(ports.comp_version.shape[0]):
        for p in range(ports.comp_ptr[c], ports.comp_ptr[c + 1]):
            num = ports.end_num[ports.comp_end[p]]
            num[NUM_X_TRIAL] = num[NUM_X1] if order == 1 else 0.5 * (num[NUM_X1] + num[NUM_X2])
        st = _step_with(ports, c, t, dt, NUM_X_TRIAL)
        if st != OK:
            return st
        ports.comp_count[c, CNT_STEPS] += 1
        st = volumes_moved(ports, c)
        if st != OK:
            return st
        st = reference_from_outputs(ports, c)
        if st != OK:
            return st
    return OK


@njit(cache=True)
def volumes_moved(ports, c):
    """After a kept step of component c: for each of its ports with a volume variable, the
    volume the component took in through the port over the step (NUM_MOVED, cosim's sign:
    into the component), from the change of the FMU's own integral of the port flow. The
    stepper makes the vessel end give exactly that volume (:func:`port_volume_correction`).
    Returns the status."""
    for p in range(ports.comp_ptr[c], ports.comp_ptr[c + 1]):
        e = ports.comp_end[p]
        vr = ports.end_vr[e, 2]
        if vr < 0:
            continue
        st, v = fmi_get(ports.comp_version[c], ports.comp_fn[c], ports.comp_inst[c], vr,
                        ports.comp_scratch[c])
        ports.comp_count[c, CNT_CALLS] += 1
        if st >= 2:
            return _failed(ports, c, CALL_GET, st)
        num = ports.end_num[e]
        num[NUM_MOVED] = (v - num[NUM_V_PREV]) * num[NUM_IN_F] * num[NUM_OUT_F]
        num[NUM_V_PREV] = v
    return OK


@njit(cache=True)
def port_volume_correction(ports, e, side, dt, q_end):
    """The conservative exchange at a port with a volume variable: the end flow [m^3/s, +x]
    that carries over the step exactly the volume the component took in (NUM_MOVED), and the
    volume [m^3] the vessel's end cell must give up beyond what the face flow ``q_end`` (the
    stage average) carried. Both 0 change without a volume variable."""
    if ports.end_vr[e, 2] < 0 or ports.end_comp[e] < 0:
        return q_end, 0.0
    moved = ports.end_num[e, NUM_MOVED]           # into the component = out of the vessel
    extra = moved - side * q_end * dt
    return q_end + side * extra / dt, extra


@njit(cache=True)
def reference_from_outputs(ports, c):
    """After a kept step of component c: its port outputs and feedthrough (directional
    derivative, where the FMU provides it; kept without a call while it is seen to be
    constant, see the module doc) become the reference response."""
    ver = ports.comp_version[c]
    fn = ports.comp_fn[c]
    inst = ports.comp_inst[c]
    recheck = ports.comp_count[c, CNT_STEPS] % AFFINE_RECHECK == 0
    for p in range(ports.comp_ptr[c], ports.comp_ptr[c + 1]):
        e = ports.comp_end[p]
        num = ports.end_num[e]
        num[NUM_X_REF] = num[NUM_X_TRIAL]
        num[NUM_Y_REF] = num[NUM_Y_TRIAL]
        if ports.comp_deriv[c] and (recheck or num[NUM_D_SAME] < AFFINE_STEPS):
            st, d = fmi_derivative(ver, fn, inst, ports.end_vr[e, 1], ports.end_vr[e, 0],
                                   ports.comp_scratch[c])
            ports.comp_count[c, CNT_CALLS] += 1
            if st >= 2:
                return _failed(ports, c, CALL_DERIV, st)
            d *= num[NUM_IN_F] * num[NUM_OUT_F]
            if abs(d - num[NUM_D]) <= AFFINE_RTOL * abs(num[NUM_D]):
                num[NUM_D_SAME] += 1
            else:
                num[NUM_D_SAME] = 0
            num[NUM_D] = d
    return OK


@njit(cache=True)
def sample_components(ports, out):
    """The recorded component variables (probe_comp, probe_vr) into out. Returns the status."""
    for q in range(ports.probe_comp.shape[0]):
        c = ports.probe_comp[q]
        st, y = fmi_get(ports.comp_version[c], ports.comp_fn[c], ports.comp_inst[c],
                        ports.probe_vr[q], ports.comp_scratch[c])
        ports.comp_count[c, CNT_CALLS] += 1
        if st >= 2:
            return _failed(ports, c, CALL_GET, st)
        out[q] = y
    return OK
