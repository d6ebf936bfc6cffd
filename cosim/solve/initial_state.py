"""A warm start: the network's steady state under its mean inflow.

Starting at rest (``A = A0``, ``Q = 0``, capacitors at ``P_out``, as openBF and the paper do)
costs several cardiac cycles of charging the terminal capacitors (their time constants
``R_d C`` are of the order of a second). The periodic state does not depend on the start, so
cosim starts, by default, from the steady solution under the *mean* of each prescribed inflow:

* each vessel is a resistor for the mean flow, ``R_v = int rho K_f / A0^2 dx`` (Poiseuille-like
  friction of the momentum equation; the convective term is neglected);
* a terminal resistance or RCR is ``R`` (``R_p + R_d``) to ``P_out``, and so is a component
  whose model cosim knows (:mod:`cosim.model.components.steady`); a non-reflecting end is the
  characteristic impedance ``rho c0 / A0`` to the end's initial pressure; a closed end carries
  no flow; a prescribed pressure fixes its node; a prescribed flow or velocity injects its mean;
* the node pressures solve Kirchhoff's law (a sparse linear system), and then every cell gets the
  pressure interpolated along its vessel (``A = A(p)``) and its vessel's mean flow, every RCR
  capacitor its mean pressure ``P_out + Q R_d``, and every component its steady initial state.

If a prescribed end's mean cannot be taken (a function without a period) the state stays at rest.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.sparse import lil_matrix
from scipy.sparse.linalg import MatrixRankWarning, spsolve

from cosim.model.boundary_conditions import mean_of
from cosim.core.errors import InputError
from cosim.numerics import codes
from cosim.physics.tube_laws import VEIN, VEIN_EPS
from cosim.solve.solver import NetworkSolver


def apply_mean_flow_state(solver: NetworkSolver, period: float | None = None) -> bool:
    """Set the solver's state to the mean-flow steady state. Returns False if it could not."""
    net = solver.network
    rho = solver.blood.rho
    node_names = sorted({n for pair in net.nodes for n in pair})
    index = {n: i for i, n in enumerate(node_names)}
    N = len(node_names)
    G = lil_matrix((N, N))        # sparse: a chain of 20,000 vessels would need 3.2 GB dense
    b = np.zeros(N)
    fixed: dict[int, float] = {}
    R_v = []
    for i, v in enumerate(net.vessels):
        a0 = v.law.A0
        kf = solver.kf[i]
        R = float(np.sum(rho * kf / a0**2) * v.dx)
        # an inviscid vessel has no friction resistance: a tiny fraction of its characteristic
        # impedance rho c0 / A0 keeps the system regular
        z0 = rho * float(v.law.wave_speed(v.law.A0[:1], rho)[0]) / float(a0[0])
        R = max(R, 1e-9 * z0)
        R_v.append(R)
        a, c = index[net.nodes[i][0]], index[net.nodes[i][1]]
        g = 1.0 / R
        G[a, a] += g
        G[c, c] += g
        G[a, c] -= g
        G[c, a] -= g
    for (i, side), cond in net.conditions.items():
        node = index[net.nodes[i][side]]
        sign = 1.0 if side == 0 else -1.0          # +x flow at a start node enters the network
        v = net.vessels[i]
        cell = 0 if side == 0 else -1
        kind = cond.kind
        if kind == codes.END_FLOW:
            q = mean_of(cond.waveform, period)
            if q is None:
                return False
            b[node] += sign * q
        elif kind == codes.END_VELOCITY:
            u = mean_of(cond.waveform, period)
            if u is None:
                return False
            b[node] += sign * u * float(v.law.A0[cell])
        elif kind in (codes.END_PRESSURE, codes.END_AREA):
            m = mean_of(cond.waveform, period)
            if m is None:
                return False
            if kind == codes.END_AREA:
                m = float(v.law.resampled([cell]).pressure([m])[0])
            fixed[node] = m
        elif kind in (codes.END_RESISTANCE, codes.END_RCR):
            par = cond.parameters()
            R = par[codes.PAR_R] + (par[codes.PAR_RD] if kind == codes.END_RCR else 0.0)
            G[node, node] += 1.0 / R
            b[node] += par[codes.PAR_POUT] / R
        elif kind in (codes.END_NONREFLECTING, codes.END_REFLECTION):
            end_law = v.law.resampled([cell])
            a0 = float(end_law.A0[0])
            Z = rho * float(end_law.wave_speed(end_law.A0, rho)[0]) / a0
            if kind == codes.END_REFLECTION:
                rt = cond.R_t
                if rt >= 1.0:
                    continue
                Z *= (1 + rt) / (1 - rt)
            G[node, node] += 1.0 / Z
            b[node] += float(v.law.P0[cell]) / Z
        elif kind in (codes.END_PORT_P, codes.END_PORT_Q):
            from cosim.model.components.steady import steady_model
            model = steady_model(cond, period)
            if model is None:
                return False
            R, p_ref, _ = model
            G[node, node] += 1.0 / R
            b[node] += p_ref / R
        elif kind == codes.END_PERIODIC:
            return False
        else:
            raise InputError(f"the warm start does not know the end condition "
                             f"{cond.describe()} (kind {kind})", key="initial_state",
                             value="mean_flow", allowed="rest, or a known end condition")
    for node, p in fixed.items():
        G.rows[node], G.data[node] = [node], [1.0]
        b[node] = p
    with warnings.catch_warnings():
        warnings.simplefilter("error", MatrixRankWarning)
        try:
            p_nodes = spsolve(G.tocsc(), b)
        except (MatrixRankWarning, RuntimeError):
            return False
    if not np.all(np.isfinite(p_nodes)):
        return False
    A_new, Q_new = solver.A.copy(), solver.Q.copy()
    for i, v in enumerate(net.vessels):
        pa, pb = p_nodes[index[net.nodes[i][0]]], p_nodes[index[net.nodes[i][1]]]
        q = (pa - pb) / R_v[i]
        p = pa + (pb - pa) * v.x / v.length
        A = v.law.area(p)
        if np.any(~(A > 0)) or (v.law.code == VEIN and np.any(
                (A <= 1.1 * VEIN_EPS * v.law.A0) | (A >= 3.9 * v.law.A0))):
            return False
        sl = solver.cells(i)
        A_new[sl], Q_new[sl] = A, q
    solver.A[:], solver.Q[:] = A_new, Q_new
    for (i, side), cond in net.conditions.items():
        e = 2 * i + side
        if cond.kind == codes.END_RCR:
            node = index[net.nodes[i][side]]
            par = cond.parameters()
            q_term = (p_nodes[node] - par[codes.PAR_POUT]) / (par[codes.PAR_R] + par[codes.PAR_RD])
            solver.end_st[e, codes.ST_PC] = par[codes.PAR_POUT] + q_term * par[codes.PAR_RD]
        elif cond.kind in (codes.END_PORT_P, codes.END_PORT_Q):
            from cosim.model.components.steady import steady_model
            R, p_ref, start = steady_model(cond, period)
            p = p_nodes[index[net.nodes[i][side]]]
            cond.component.initial_parameters.update(start(p, (p - p_ref) / R))
    solver.reset_incoming_invariants()
    if solver.fixed_dt:
        solver._check_fixed_dt()
    else:
        solver.set_dt(solver.stable_dt(), counted=False)
    return True
