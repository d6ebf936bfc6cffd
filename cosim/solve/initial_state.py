"""A warm start: the network's steady state under its mean inflow.

Starting at rest (``A = A0``, ``Q = 0``, capacitors at ``P_out``, as openBF and the paper do)
costs several cardiac cycles of charging the terminal capacitors (their time constants
``R_d C`` are of the order of a second). The periodic state does not depend on the start, so
cosim starts, by default, from the steady solution under the *mean* of each prescribed inflow:

* each vessel is a resistor for the mean flow, ``R_v = int rho K_f / A0^2 dx`` (Poiseuille-like
  friction of the momentum equation; the convective term is neglected);
* every end enters as its kind's warm-start rule says (its record in
  :mod:`cosim.model.end_kinds`, looked up by the condition's kernel code): a terminal
  resistance or RCR is ``R`` (``R_p + R_d``) to ``P_out``, and so is a component whose model
  cosim knows (its record in :mod:`cosim.model.components.records`); a non-reflecting end is
  the characteristic impedance ``rho c0 / A0`` to the end's initial pressure; a closed end
  carries no flow; a prescribed pressure fixes its node; a prescribed flow or velocity injects
  its mean;
* the node pressures solve Kirchhoff's law (a sparse linear system), and then every cell gets
  the pressure interpolated along its vessel (``A = A(p)``) and its vessel's mean flow, every
  RCR capacitor its mean pressure ``P_out + Q R_d``, and every component its steady initial
  state.

If a prescribed end's mean cannot be taken (a function without a period) the state stays at rest.
"""

from __future__ import annotations

import warnings

import numpy as np

from cosim.core.errors import InputError
from cosim.model import end_kinds
from cosim.physics.tube_laws import VEIN, VEIN_EPS
from cosim.solve.solver import NetworkSolver


DENSE_NODES = 400
"""Networks of at most this many nodes are solved dense (numpy: 1.3 MB at the limit, and no
scipy import, about a tenth of a second of a small run's start-up); larger ones sparse."""


def _held(N, edges, grounded) -> bool:
    """Whether every connected part of the network holds a pressure (a fixed pressure or a
    resistance to one): else Kirchhoff's matrix is singular, the part's pressure level
    undetermined. This test is exact; an LU factorisation's zero pivot is not (round-off
    leaves a tiny pivot, and the solve returns an arbitrary level)."""
    parent = list(range(N))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, c in edges:
        parent[root(a)] = root(c)
    held = {root(n) for n in grounded}
    return all(root(n) in held for n in range(N))


def _dense_solve(N, rows, cols, vals, b) -> np.ndarray | None:
    """``G p = b`` with ``G`` from triplets (duplicates summed, as a sparse matrix does), or
    None if singular."""
    G = np.zeros((N, N))
    np.add.at(G, (rows, cols), vals)
    try:
        return np.linalg.solve(G, b)
    except np.linalg.LinAlgError:
        return None


def _sparse_solve(N, rows, cols, vals, b) -> np.ndarray | None:
    """``G p = b`` with scipy's sparse LU (a chain of 20,000 vessels would need 3.2 GB dense),
    or None if singular."""
    # (function-level: scipy.sparse costs ~0.1 s to import, and only large networks need it)
    from scipy.sparse import coo_matrix
    from scipy.sparse.linalg import MatrixRankWarning, spsolve
    G = coo_matrix((vals, (rows, cols)), shape=(N, N)).tocsc()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MatrixRankWarning)   # singular: NaN, refused below
        try:
            return np.atleast_1d(spsolve(G, b))
        except RuntimeError:
            return None


def apply_mean_flow_state(solver: NetworkSolver, period: float | None = None) -> bool:
    """Set the solver's state to the mean-flow steady state. Returns False if it could not."""
    net = solver.network
    rho = solver.blood.rho
    node_names = sorted({n for pair in net.nodes for n in pair})
    index = {n: i for i, n in enumerate(node_names)}
    N = len(node_names)
    # Kirchhoff's matrix as sparse triplets: a chain of 20,000 vessels would need 3.2 GB dense
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    b = np.zeros(N)
    fixed: dict[int, float] = {}
    R_v = []
    edges: list[tuple[int, int]] = []             # the vessels, as (node, node)
    grounded: set[int] = set()                    # nodes with a resistance to a pressure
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
        edges.append((a, c))
        rows += (a, c, a, c)
        cols += (a, c, c, a)
        vals += (g, g, -g, -g)
    starts = []                                   # (end, node, start) once p is known
    for (i, side), cond in net.conditions.items():
        node = index[net.nodes[i][side]]
        sign = 1.0 if side == 0 else -1.0          # +x flow at a start node enters the network
        v = net.vessels[i]
        record = end_kinds.by_code(cond.kind)
        if record is None:
            raise InputError(f"the warm start does not know the end condition "
                             f"{cond.describe()} (kind {cond.kind})", key="initial_state",
                             value="mean_flow", allowed="rest, or a known end condition")
        st = record.steady(cond, end_kinds.Site(v.law, 0 if side == 0 else -1, rho), period)
        if st is None:
            return False
        if st.Q is not None:
            b[node] += sign * st.Q
        elif st.p is not None:
            fixed[node] = st.p
        elif st.R is not None:
            rows.append(node)
            cols.append(node)
            vals.append(1.0 / st.R)
            grounded.add(node)
            b[node] += st.P_ref / st.R
        if st.start is not None:
            starts.append((2 * i + side, node, st.start))
    rows_a, cols_a, vals_a = np.array(rows, dtype=np.int64), np.array(cols, dtype=np.int64), \
        np.array(vals)
    free = ~np.isin(rows_a, list(fixed))            # a fixed node's row becomes p = p_fixed
    for node, p in fixed.items():
        b[node] = p
    fixed_nodes = np.array(sorted(fixed), dtype=np.int64)
    vals_g = np.concatenate([vals_a[free], np.ones(len(fixed_nodes))])
    rows_g = np.concatenate([rows_a[free], fixed_nodes])
    cols_g = np.concatenate([cols_a[free], fixed_nodes])
    if not _held(N, edges, grounded | set(fixed)):
        return False
    if N <= DENSE_NODES:
        p_nodes = _dense_solve(N, rows_g, cols_g, vals_g, b)
    else:
        p_nodes = _sparse_solve(N, rows_g, cols_g, vals_g, b)
    if p_nodes is None or not np.all(np.isfinite(p_nodes)):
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
    for e, node, start in starts:
        start(p_nodes[node], solver.end_st[e])
    solver.reset_incoming_invariants()
    if solver.fixed_dt:
        solver._check_fixed_dt()
    else:
        solver.set_dt(solver.stable_dt(), counted=False)
    return True
