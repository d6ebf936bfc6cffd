"""Time stepping of one vessel with its two end conditions, compiled: the hot loop.

A step from ``t_n`` to ``t_{n+1} = t0 + (n + 1) dt``:

* order 1 (the paper's scheme): forward Euler, ``U^{n+1} = U^n + dt L(U^n, t_n)``;
* order 2: Heun / SSP-RK2, ``U' = U^n + dt L(U^n, t_n)``,
  ``U^{n+1} = (U^n + U' + dt L(U', t_{n+1})) / 2``.

``L`` evaluates the end states (:mod:`cosim.numerics.ends`) and the face fluxes
(:mod:`cosim.numerics.kinetic`). Time-dependent end data are passed as the values at the step
times of the chunk (``series[end, k]`` at ``t0 + (n0 + k) dt``), so that no Python code runs
inside the loop. The loop stops at the first failure and returns its status with the step and
place; the state arrays then hold the last good state (nothing half-updated).

The CFL condition ``dt max(|u| + sqrt(3) gamma) <= C dx`` is checked at every step before the
update, with the limit ``C = cfl_limit``.
"""

from __future__ import annotations

import math

from numba import njit

from cosim.numerics.codes import (
    DIAG_COURANT, DIAG_NEWTON, DIAG_NEWTON_MAX, DIAG_VOL_LEFT, DIAG_VOL_RIGHT, FAIL_AREA,
    FAIL_CFL, FAIL_NEWTON, OK,
)
from cosim.numerics.ends import commit_end, end_state
from cosim.numerics.kinetic import (
    S_A1, S_AL, S_AR, S_DA, S_DQ, S_FA, S_Q1, S_UL, S_UR, assemble, boundary_face_flux, edges,
    interior_fluxes, pressure_integral, rhs_first_order_uniform,
)


@njit(cache=True)
def _end(side_index, a_e, u_e, law, A0, K, P0, rho, end_kind, end_par, end_st, value, tau, diag):
    side = -1.0 if side_index == 0 else 1.0
    a, u, it, ok = end_state(end_kind[side_index], side, a_e, u_e, law, A0, K, P0, rho,
                             end_par[side_index], end_st[side_index], value, tau)
    diag[DIAG_NEWTON] += it
    if it > diag[DIAG_NEWTON_MAX]:
        diag[DIAG_NEWTON_MAX] = it
    return a, u, ok


@njit(cache=True)
def evaluate(A, Q, law, A0, K, P0, fA0, fK, fP0, fgen, fast, rho, kf, gsin, dx, order, limiter,
             periodic, end_kind, end_par, end_st, v_left, v_right, tau, S, dA, dQ, diag):
    """L(U): dA/dt and dQ/dt into dA, dQ. Returns (status, where, max CFL speed, Q at x=0, Q at x=L)."""
    n = A.shape[0]
    if fast:
        a0 = A[0]
        an = A[n - 1]
        if not (a0 > 0.0 and an > 0.0):
            return FAIL_AREA, 0 if not (a0 > 0.0) else n - 1, 0.0, 0.0, 0.0
        al, ul, okl = _end(0, a0, Q[0] / a0, law, A0[0], K[0], P0[0], rho, end_kind, end_par,
                           end_st, v_left, tau, diag)
        if not okl:
            return FAIL_NEWTON, 0, 0.0, 0.0, 0.0
        ar, ur, okr = _end(1, an, Q[n - 1] / an, law, A0[n - 1], K[n - 1], P0[n - 1], rho,
                           end_kind, end_par, end_st, v_right, tau, diag)
        if not okr:
            return FAIL_NEWTON, 1, 0.0, 0.0, 0.0
        fal = al * ul
        far = ar * ur
        st, where, smax = rhs_first_order_uniform(
            A, Q, law, A0, K, rho, kf, dx,
            fal, fal * ul + pressure_integral(law, al, A0[0], K[0], rho),
            far, far * ur + pressure_integral(law, ar, A0[n - 1], K[n - 1], rho), dA, dQ)
        return st, where, smax, fal, far
    st, where, smax = edges(A, Q, law, A0, K, P0, rho, gsin, dx, order, limiter, periodic, S)
    if st != OK:
        return st, where, smax, 0.0, 0.0
    interior_fluxes(law, A0, K, fA0, fK, fP0, fgen, rho, periodic, S)
    if not periodic:
        al, ul, okl = _end(0, S[S_AL, 0], S[S_UL, 0], law, A0[0], K[0], P0[0], rho, end_kind,
                           end_par, end_st, v_left, tau, diag)
        if not okl:
            return FAIL_NEWTON, 0, smax, 0.0, 0.0
        ar, ur, okr = _end(1, S[S_AR, n - 1], S[S_UR, n - 1], law, A0[n - 1], K[n - 1], P0[n - 1],
                           rho, end_kind, end_par, end_st, v_right, tau, diag)
        if not okr:
            return FAIL_NEWTON, 1, smax, 0.0, 0.0
        boundary_face_flux(law, al, ul, A0[0], K[0], rho, 0, S)
        boundary_face_flux(law, ar, ur, A0[n - 1], K[n - 1], rho, n, S)
    assemble(Q, kf, dx, S, dA, dQ)
    return OK, -1, smax, S[S_FA, 0], S[S_FA, n]


@njit(cache=True)
def advance(A, Q, law, A0, K, P0, fA0, fK, fP0, fgen, fast, rho, kf, gsin, dx, dt, n_steps,
            order, limiter, periodic, cfl_limit, end_kind, end_par, end_st, series, S, diag):
    """Advance (A, Q) in place by n_steps steps of size dt.

    Returns (status, step index within the chunk, where, value): ``where`` is the cell (area
    failures) or the end (0 at x = 0, 1 at x = L; Newton failures); ``value`` is the CFL speed
    [m/s] for a CFL failure.
    """
    n = A.shape[0]
    dA = S[S_DA, :n]
    dQ = S[S_DQ, :n]
    A1 = S[S_A1, :n]
    Q1 = S[S_Q1, :n]
    for k in range(n_steps):
        st, where, smax, ql, qr = evaluate(
            A, Q, law, A0, K, P0, fA0, fK, fP0, fgen, fast, rho, kf, gsin, dx, order, limiter,
            periodic, end_kind, end_par, end_st, series[0, k], series[1, k], 0.0, S, dA, dQ, diag)
        if st != OK:
            return st, k, where, smax
        courant = dt * smax / dx
        if courant > diag[DIAG_COURANT]:
            diag[DIAG_COURANT] = courant
        if courant > cfl_limit:
            return FAIL_CFL, k, -1, smax
        for i in range(n):
            A1[i] = A[i] + dt * dA[i]
            Q1[i] = Q[i] + dt * dQ[i]
        if order == 2:
            st, where, smax, ql2, qr2 = evaluate(
                A1, Q1, law, A0, K, P0, fA0, fK, fP0, fgen, fast, rho, kf, gsin, dx, order,
                limiter, periodic, end_kind, end_par, end_st, series[0, k + 1], series[1, k + 1],
                dt, S, dA, dQ, diag)
            if st != OK:
                return st, k, where, smax
            for i in range(n):
                A1[i] = 0.5 * (A[i] + A1[i] + dt * dA[i])
                Q1[i] = 0.5 * (Q[i] + Q1[i] + dt * dQ[i])
            ql = 0.5 * (ql + ql2)
            qr = 0.5 * (qr + qr2)
        for i in range(n):
            if not (A1[i] > 0.0 and math.isfinite(Q1[i])):
                return FAIL_AREA, k, i, A1[i]
        for i in range(n):
            A[i] = A1[i]
            Q[i] = Q1[i]
        if not periodic:
            commit_end(end_kind[0], -1.0, end_par[0], end_st[0], ql, dt)
            commit_end(end_kind[1], 1.0, end_par[1], end_st[1], qr, dt)
            diag[DIAG_VOL_LEFT] += dt * ql
            diag[DIAG_VOL_RIGHT] += dt * qr
    return OK, n_steps, -1, 0.0
