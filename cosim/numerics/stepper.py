"""Time stepping of a vessel network, compiled: the hot loop.

A step from ``t_n`` to ``t_{n+1} = t0 + (n + 1) dt``:

* order 1 (the paper's scheme): forward Euler, ``U^{n+1} = U^n + dt L(U^n, t_n)``;
* order 2: Heun / SSP-RK2, ``U' = U^n + dt L(U^n, t_n)``,
  ``U^{n+1} = (U^n + U' + dt L(U', t_{n+1})) / 2``.

``L`` is evaluated in the two phases of openBF's step, over a packed layout of all vessels
(cells of vessel v at ``off[v]:off[v+1]``, its faces at ``off[v]+v : off[v+1]+v+1``):

1. every vessel's edge states (:func:`cosim.numerics.kinetic.edges`);
2. every vessel end from the previous phase alone: end conditions
   (:mod:`cosim.numerics.ends`) and junctions (:mod:`cosim.numerics.junctions`);
3. every vessel's face fluxes and right-hand side, independently.

Time-dependent end data are passed as values at the step times of the chunk
(``series[end, k]`` at ``t0 + (n0 + k) dt``), so that no Python runs inside the loop. The loop
stops at the first failure and returns its status and place; the state then holds the last good
step. The CFL condition ``dt max(|u| + sqrt(3) gamma)/dx <= cfl_limit`` is checked at every step
before the update.
"""

from __future__ import annotations

import math

import numpy as np
from cosim._jit import njit

from cosim.numerics.codes import (
    DIAG_COURANT, DIAG_JUNCTION, DIAG_NEWTON, DIAG_NEWTON_MAX, END_JUNCTION, END_PERIODIC,
    FAIL_AREA, FAIL_CFL, FAIL_JUNCTION, FAIL_NEWTON, OK,
)
from cosim.numerics.ends import commit_end, end_state
from cosim.numerics.junctions import solve_junction
from cosim.numerics.kinetic import (
    S_AL, S_AR, S_FA, S_UL, S_UR, assemble, boundary_face_flux, edges, interior_fluxes,
    pressure_integral, rhs_first_order_uniform, rhs_second_order_uniform,
    rhs_artery,
)
from cosim.physics.tube_laws import ARTERY, area_in_range, pressure


@njit(cache=True)
def vessel_ends(A, Q, off, law, A0, K, P0, fast, periodic, rho, gsin, dx, order, limiter,
                end_kind, end_par, end_st, values, tau, jptr, jend, S, endA, endU, eA, eU, J,
                Jlaw, Jwork, diag):
    """Phases 1 and 2: edge states of every vessel, then the state at every vessel end.

    Returns (status, vessel, where, max over vessels of (|u| + sqrt3 gamma)/dx [1/s]) with the
    rate of the general-path vessels only (fast vessels report theirs in phase 3).
    """
    nv = off.shape[0] - 1
    rate = 0.0
    # phase 1: edge states
    for v in range(nv):
        lo = off[v]
        hi = off[v + 1]
        f0 = lo + v
        if fast[v]:
            for e, i in ((2 * v, lo), (2 * v + 1, hi - 1)):
                if not (A[i] > 0.0):
                    return FAIL_AREA, v, i - lo, rate
                eA[e] = A[i]
                eU[e] = Q[i] / A[i]
            continue
        Sv = S[:, f0:f0 + hi - lo + 1]
        st, where, smax = edges(A[lo:hi], Q[lo:hi], law[v], A0[lo:hi], K[lo:hi], P0[lo:hi], rho,
                                gsin[v], dx[v], order, limiter, periodic[v], Sv)
        if st != OK:
            return st, v, where, rate
        if smax / dx[v] > rate:
            rate = smax / dx[v]
        n = hi - lo
        eA[2 * v] = Sv[S_AL, 0]
        eU[2 * v] = Sv[S_UL, 0]
        eA[2 * v + 1] = Sv[S_AR, n - 1]
        eU[2 * v + 1] = Sv[S_UR, n - 1]
    # phase 2: vessel ends -- end conditions, then junctions
    for e in range(2 * nv):
        kind = end_kind[e]
        if kind == END_JUNCTION or kind == END_PERIODIC:
            continue
        v = e // 2
        i = off[v] if e % 2 == 0 else off[v + 1] - 1
        side = -1.0 if e % 2 == 0 else 1.0
        a, u, it, ok = end_state(kind, side, eA[e], eU[e], law[v], A0[i], K[i], P0[i], rho,
                                 end_par[e], end_st[e], values[e], tau)
        diag[DIAG_NEWTON] += it
        if it > diag[DIAG_NEWTON_MAX]:
            diag[DIAG_NEWTON_MAX] = it
        if not ok:
            return FAIL_NEWTON, v, e % 2, rate
        endA[e] = a
        endU[e] = u
    for j in range(jptr.shape[0] - 1):
        m = 0
        for p in range(jptr[j], jptr[j + 1]):
            e = jend[p]
            v = e // 2
            i = off[v] if e % 2 == 0 else off[v + 1] - 1
            J[0, m] = -1.0 if e % 2 == 0 else 1.0
            Jlaw[m] = law[v]
            J[1, m] = A0[i]
            J[2, m] = K[i]
            J[3, m] = P0[i]
            J[4, m] = eA[e]
            J[5, m] = eU[e]
            m += 1
        it, ok = solve_junction(m, J[0], Jlaw, J[1], J[2], J[3], J[4], J[5], rho, J[6], J[7],
                                J[8], Jwork)
        diag[DIAG_JUNCTION] += it
        if not ok:
            return FAIL_JUNCTION, jend[jptr[j]] // 2, j, rate
        m = 0
        for p in range(jptr[j], jptr[j + 1]):
            e = jend[p]
            endA[e] = J[6, m]
            endU[e] = J[7, m]
            m += 1
    return OK, -1, -1, rate


@njit(cache=True)
def evaluate(A, Q, off, law, A0, K, P0, fA0, fK, fP0, fgen, rA0, iK, frA0, fast, periodic,
             rho, kf, gsin, dx,
             order, limiter, end_kind, end_par, end_st, values, tau, jptr, jend, S, dA, dQ,
             endA, endU, eA, eU, J, Jlaw, Jwork, diag):
    """L(U) for the whole network into dA, dQ; end states into endA, endU.

    Returns (status, vessel, where, max over vessels of (|u| + sqrt3 gamma)/dx [1/s]).
    ``where`` is a cell (area failures), an end side 0/1 (end Newton) or a junction index.
    """
    st, v, where, rate = vessel_ends(A, Q, off, law, A0, K, P0, fast, periodic, rho, gsin, dx,
                                     order, limiter, end_kind, end_par, end_st, values, tau,
                                     jptr, jend, S, endA, endU, eA, eU, J, Jlaw, Jwork, diag)
    if st != OK:
        return st, v, where, rate
    nv = off.shape[0] - 1
    # phase 3: fluxes and right-hand sides, vessel by vessel
    for v in range(nv):
        lo = off[v]
        hi = off[v + 1]
        n = hi - lo
        f0 = lo + v
        al = endA[2 * v]
        ul = endU[2 * v]
        ar = endA[2 * v + 1]
        ur = endU[2 * v + 1]
        if fast[v]:
            fal = al * ul
            far = ar * ur
            fql = fal * ul + pressure_integral(law[v], al, A0[lo], K[lo], rho)
            fqr = far * ur + pressure_integral(law[v], ar, A0[hi - 1], K[hi - 1], rho)
            if order == 1 and not (law[v] == ARTERY and fgen[f0:f0 + n + 1].any()):
                st, where, smax = rhs_first_order_uniform(
                    A[lo:hi], Q[lo:hi], law[v], A0[lo:hi], K[lo:hi], rho, kf[v], dx[v],
                    fal, fql, far, fqr, dA[lo:hi], dQ[lo:hi])
            elif law[v] == ARTERY:
                st, where, smax = rhs_artery(
                    A[lo:hi], Q[lo:hi], rA0[lo:hi], K[lo:hi], iK[lo:hi], P0[lo:hi],
                    frA0[f0:f0 + n + 1],
                    fK[f0:f0 + n + 1], fP0[f0:f0 + n + 1], fgen[f0:f0 + n + 1], rho, kf[v],
                    dx[v], order, limiter, fal, fql, far, fqr, dA[lo:hi], dQ[lo:hi])
            else:
                st, where, smax = rhs_second_order_uniform(
                    A[lo:hi], Q[lo:hi], law[v], A0[lo:hi], K[lo:hi], P0[lo:hi], rho, kf[v],
                    dx[v], limiter, fal, fql, far, fqr, dA[lo:hi], dQ[lo:hi])
            if st != OK:
                return st, v, where, rate
            if smax / dx[v] > rate:
                rate = smax / dx[v]
            continue
        Sv = S[:, f0:f0 + n + 1]
        interior_fluxes(law[v], A0[lo:hi], K[lo:hi], fA0[f0:f0 + n + 1], fK[f0:f0 + n + 1],
                        fP0[f0:f0 + n + 1], fgen[f0:f0 + n + 1], rho, periodic[v], Sv)
        if not periodic[v]:
            boundary_face_flux(law[v], al, ul, A0[lo], K[lo], rho, 0, Sv)
            boundary_face_flux(law[v], ar, ur, A0[hi - 1], K[hi - 1], rho, n, Sv)
        else:
            endA[2 * v] = endA[2 * v + 1] = 1.0
            endU[2 * v] = endU[2 * v + 1] = Sv[S_FA, 0]
        assemble(Q[lo:hi], kf[v], dx[v], Sv, dA[lo:hi], dQ[lo:hi])
    return OK, -1, -1, rate


@njit(cache=True)
def advance(A, Q, off, law, A0, K, P0, fA0, fK, fP0, fgen, rA0, iK, frA0, fast, periodic,
            rho, kf, gsin, dx, dt,
            n_steps, order, limiter, cfl_limit, end_kind, end_par, end_st, series, jptr, jend, S,
            dA, dQ, A1, Q1, endA, endU, eA, eU, qsum, vol, J, Jlaw, Jwork, diag,
            sample_every, pv, plo, phi, pw, samples):
    """Advance (A, Q) in place by n_steps steps of size dt.

    ``vol[e]`` accumulates the volume through each vessel end [m^3] (positive in +x). With
    ``sample_every > 0`` the probes of the plan (pv, plo, phi, pw; see :func:`sample_probes`)
    are recorded into ``samples[j]`` after every ``sample_every`` steps.
    Returns (status, steps taken, vessel, where, value); ``value`` is the largest
    (|u| + sqrt3 gamma)/dx [1/s] for a CFL failure, the failing area [m^2] when an updated
    area leaves its tube law's range, NaN otherwise. ``samples[:steps taken // sample_every]``
    are written (a failure while sampling leaves that step's sample out: its state is kept
    for the error message, but the step is not counted).
    """
    nc = A.shape[0]
    ne = end_kind.shape[0]
    for k in range(n_steps):
        st, v, where, rate = evaluate(
            A, Q, off, law, A0, K, P0, fA0, fK, fP0, fgen, rA0, iK, frA0, fast, periodic, rho,
            kf, gsin, dx, order, limiter, end_kind, end_par, end_st, series[:, k], 0.0, jptr, jend, S, dA, dQ,
            endA, endU, eA, eU, J, Jlaw, Jwork, diag)
        if st != OK:
            return st, k, v, where, math.nan
        courant = dt * rate
        if courant > diag[DIAG_COURANT]:
            diag[DIAG_COURANT] = courant
        if courant > cfl_limit:
            return FAIL_CFL, k, -1, -1, rate
        for e in range(ne):
            qsum[e] = endA[e] * endU[e]
        for i in range(nc):
            A1[i] = A[i] + dt * dA[i]
            Q1[i] = Q[i] + dt * dQ[i]
        if order == 2:
            st, v, where, rate = evaluate(
                A1, Q1, off, law, A0, K, P0, fA0, fK, fP0, fgen, rA0, iK, frA0, fast, periodic, rho,
                kf, gsin, dx, order, limiter, end_kind, end_par, end_st, series[:, k + 1], dt, jptr, jend,
                S, dA, dQ, endA, endU, eA, eU, J, Jlaw, Jwork, diag)
            if st != OK:
                return st, k, v, where, math.nan
            for i in range(nc):
                A1[i] = 0.5 * (A[i] + A1[i] + dt * dA[i])
                Q1[i] = 0.5 * (Q[i] + Q1[i] + dt * dQ[i])
            for e in range(ne):
                qsum[e] = 0.5 * (qsum[e] + endA[e] * endU[e])
        for vv in range(off.shape[0] - 1):
            for i in range(off[vv], off[vv + 1]):
                if not (area_in_range(law[vv], A1[i], A0[i]) and math.isfinite(Q1[i])):
                    return FAIL_AREA, k, vv, i - off[vv], A1[i]
        for i in range(nc):
            A[i] = A1[i]
            Q[i] = Q1[i]
        for e in range(ne):
            commit_end(end_kind[e], -1.0 if e % 2 == 0 else 1.0, end_par[e], end_st[e], qsum[e], dt)
            vol[e] += dt * qsum[e]
        if sample_every > 0 and (k + 1) % sample_every == 0:
            st, v, where, _ = vessel_ends(A, Q, off, law, A0, K, P0, fast, periodic, rho, gsin, dx,
                                          order, limiter, end_kind, end_par, end_st,
                                          series[:, k + 1], 0.0, jptr, jend, S, endA, endU, eA,
                                          eU, J, Jlaw, Jwork, diag)
            if st != OK:
                return st, k, v, where, math.nan
            periodic_ends(A, Q, off, periodic, endA, endU)
            sample_probes(A, Q, off, law, A0, K, P0, endA, endU, pv, plo, phi, pw,
                          samples[(k + 1) // sample_every - 1])
    return OK, n_steps, -1, -1, 0.0


@njit(cache=True)
def periodic_ends(A, Q, off, periodic, endA, endU):
    """End states of periodic vessels for sampling: the mean of the two end cells."""
    for v in range(off.shape[0] - 1):
        if periodic[v]:
            a = 0.5 * (A[off[v]] + A[off[v + 1] - 1])
            q = 0.5 * (Q[off[v]] + Q[off[v + 1] - 1])
            endA[2 * v] = endA[2 * v + 1] = a
            endU[2 * v] = endU[2 * v + 1] = q / a


@njit(cache=True)
def sample_probes(A, Q, off, law, A0, K, P0, endA, endU, pv, plo, phi, pw, out):
    """A, Q, u, P at probes into out (4, probes): probe k lies between nodes plo[k] and phi[k]
    of vessel pv[k] with weight pw[k] on phi; node 0 is the end at x = 0, node n + 1 the end at
    x = L, node j the centre of cell j - 1."""
    for k in range(pv.shape[0]):
        v = pv[k]
        n = off[v + 1] - off[v]
        acc = np.zeros(4)
        for node, w in ((plo[k], 1.0 - pw[k]), (phi[k], pw[k])):
            if node == 0:
                a, u, c = endA[2 * v], endU[2 * v], off[v]
            elif node == n + 1:
                a, u, c = endA[2 * v + 1], endU[2 * v + 1], off[v + 1] - 1
            else:
                c = off[v] + node - 1
                a, u = A[c], Q[c] / A[c]
            acc[0] += w * a
            acc[1] += w * a * u
            acc[2] += w * u
            acc[3] += w * pressure(law[v], a, A0[c], K[c], P0[c])
        for r in range(4):
            out[r, k] = acc[r]
