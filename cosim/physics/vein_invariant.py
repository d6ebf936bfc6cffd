"""The Riemann-invariant integral of the collapsible-tube (vein) law, tabulated once.

For ``p = P0 + K (alpha^10 - alpha^(-3/2))`` the invariant integral is
``I(A) = int_{A0}^{A} c/a da = sqrt(K/rho) J(alpha)`` with the dimensionless

    J(alpha) = int_0^{ln alpha} g(y) dy,   g(y) = sqrt(10 e^{10 y} + 1.5 e^{-1.5 y}),

which has no closed form (ERRATA item 3). ``J`` depends on nothing but ``alpha``, so one table
serves every vein: nodes ``y_j = j h`` on ``[ln 0.05, ln 4]``, values by 6-point Gauss-Legendre
quadrature per interval, evaluation by cubic Hermite interpolation with the exact derivative
``dJ/dy = g``. Interpolation error is below 1e-11 relative (checked in the tests against
adaptive quadrature).
"""

from __future__ import annotations

import math

import numpy as np
from cosim.core.jit import njit

_H = 1.0e-3
_J_MIN = int(math.floor(math.log(0.05) / _H))
_J_MAX = int(math.ceil(math.log(4.0) / _H))
Y_MIN = _J_MIN * _H
Y_MAX = _J_MAX * _H


def _g(y):
    return np.sqrt(10.0 * np.exp(10.0 * y) + 1.5 * np.exp(-1.5 * y))


def _build_table():
    y = np.arange(_J_MIN, _J_MAX + 1) * _H
    xg, wg = np.polynomial.legendre.leggauss(6)
    mid = 0.5 * (y[:-1] + y[1:])
    pts = mid[:, None] + 0.5 * _H * xg[None, :]
    seg = 0.5 * _H * (_g(pts) * wg[None, :]).sum(axis=1)
    J = np.concatenate(([0.0], np.cumsum(seg)))
    J -= J[-_J_MIN]  # node y = 0 (alpha = 1) has index -_J_MIN: J(1) = 0
    return y, J, _g(y)


_Y, _JTAB, _GTAB = _build_table()


ALPHA_MIN = math.exp(Y_MIN)
ALPHA_MAX = math.exp(Y_MAX)
"""The table's range in ``alpha = A/A0``: ``[exp(Y_MIN), exp(Y_MAX)]`` (no logarithm to test it)."""


@njit(cache=True, inline="always")
def vein_J_in_range(alpha):
    """Whether ``alpha`` lies inside the table."""
    return ALPHA_MIN <= alpha <= ALPHA_MAX


@njit(cache=True)
def vein_J(alpha):
    """J(alpha) (see module doc); NaN outside the table's range."""
    if not (ALPHA_MIN <= alpha <= ALPHA_MAX):
        return math.nan
    y = min(max(math.log(alpha), Y_MIN), Y_MAX)
    s = (y - Y_MIN) / _H
    j = int(s)
    if j >= _JTAB.shape[0] - 1:
        j = _JTAB.shape[0] - 2
    t = s - j
    t2 = t * t
    t3 = t2 * t
    return ((2 * t3 - 3 * t2 + 1) * _JTAB[j] + (t3 - 2 * t2 + t) * _H * _GTAB[j]
            + (-2 * t3 + 3 * t2) * _JTAB[j + 1] + (t3 - t2) * _H * _GTAB[j + 1])
