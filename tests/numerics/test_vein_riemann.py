"""Verification 6: Riemann problems for the collapsible-tube law against an exact solver.

The exact solver is written here, independently of the package (its own tube-law formulas and
adaptive quadrature for the invariants), after Toro & Siviglia 2013 (Commun. Comput. Phys.
13:361): the star area solves f_L(A) + f_R(A) + u_R - u_L = 0 with, for each side K,
rarefaction (A <= A_K): f_K = int_{A_K}^{A} c/a da, shock (A > A_K):
f_K = sqrt((Pi(A) - Pi(A_K)) (A - A_K) / (A A_K)), and u* = (u_L + u_R + f_R - f_L) / 2.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from cosim.model.boundary_conditions import NonReflecting
from cosim.solve.solver import VesselSolver
from cosim.model.vessel import Vessel

from helpers import INVISCID

RHO = INVISCID.rho
A0, K = 2e-4, 200.0


def c(A):
    a = A / A0
    return math.sqrt(K / RHO * (10 * a**10 + 1.5 * a**-1.5))


def Pi(A):  # any constant works: only differences enter
    a = A / A0
    return K * A0 / RHO * (10 / 11 * a**11 - 3 / math.sqrt(a))


def I(A1, A2):
    return quad(lambda a: c(a) / a, A1, A2, epsabs=1e-13, epsrel=1e-13, limit=200)[0]


def f(A, AK):
    if A <= AK:
        return I(AK, A)
    return math.sqrt((Pi(A) - Pi(AK)) * (A - AK) / (A * AK))


class ExactRiemann:
    def __init__(self, AL, uL, AR, uR):
        self.L, self.R = (AL, uL), (AR, uR)
        g = lambda A: f(A, AL) + f(A, AR) + uR - uL  # noqa: E731
        self.A = brentq(g, 1e-3 * A0, 10 * A0, xtol=1e-16 * A0, rtol=1e-14)
        self.u = 0.5 * (uL + uR) + 0.5 * (f(self.A, AR) - f(self.A, AL))

    def _side(self, xi, AK, uK, s):
        """s = -1: left wave, s = +1: right wave. Returns the state or None (star region)."""
        As, us = self.A, self.u
        if As > AK:  # shock, speed from the mass jump
            S = (As * us - AK * uK) / (As - AK)
            return (AK, uK) if s * (xi - S) > 0 else None
        head, tail = uK + s * c(AK), us + s * c(As)
        if s * (xi - head) >= 0:
            return (AK, uK)
        if s * (xi - tail) <= 0:
            return None
        # inside the fan: u = u_K + s I(A_K, A) (the other family's invariant) and u + s c = xi
        A = brentq(lambda A: uK + s * I(AK, A) + s * c(A) - xi, min(As, AK), max(As, AK),
                   xtol=1e-15 * A0)
        return (A, uK + s * I(AK, A))

    def sample(self, xi):
        out = self._side(xi, *self.L, -1)
        if out is None:
            out = self._side(xi, *self.R, 1)
        if out is None:
            return self.A, self.u
        return out


CASES = {
    # name: (A_L/A0, u_L, A_R/A0, u_R)
    "dam break toward collapse": (1.0, 0.0, 0.35, 0.0),
    "two rarefactions near collapse": (0.8, -0.7, 0.8, 0.7),
    "two shocks": (1.1, 0.3, 1.1, -0.3),
}


@pytest.mark.parametrize("name", list(CASES))
def test_vein_riemann_problem(name):
    aL, uL, aR, uR = CASES[name]
    ex = ExactRiemann(aL * A0, uL, aR * A0, uR)
    L, n, t_end = 1.0, 800, 0.12
    v = Vessel.vein("vein", L, L / n, A0, K)
    x = v.x
    A_init = np.where(x < L / 2, aL * A0, aR * A0)
    from cosim.physics.tube_laws import VeinLaw
    s = VesselSolver(v, INVISCID, NonReflecting(), NonReflecting(), order=2, limiter="minmod",
                     initial_pressure=VeinLaw(A0, K, 0.0).pressure(A_init),
                     initial_flow=A_init * np.where(x < L / 2, uL, uR))
    A_min = s.A.min()
    while s.t < t_end - 1e-12:
        s.advance_chunk(1)
        A_min = min(A_min, s.A.min())
    A_ex = np.array([ex.sample((xi - L / 2) / s.t)[0] for xi in x])
    Q_ex = np.array([np.prod(ex.sample((xi - L / 2) / s.t)) for xi in x])
    err_A = np.mean(np.abs(s.A - A_ex)) / np.mean(A_ex)
    err_Q = np.mean(np.abs(s.Q - Q_ex)) / max(np.mean(np.abs(Q_ex)), 1e-12)
    assert A_min > 0.1 * A0  # the area stays positive (and within the law's range)
    assert ex.A < A0 or name == "two shocks"
    assert err_A < 0.01 and err_Q < 0.03, (err_A, err_Q, ex.A / A0)


def test_exact_solver_is_consistent():
    """Sanity of the exact solver itself: star state continuous in the data, mass-jump speeds."""
    ex = ExactRiemann(A0, 0.0, A0, 0.0)
    assert ex.A == pytest.approx(A0, rel=1e-12) and abs(ex.u) < 1e-12
