"""The calibrator: a minimal compiled kinetic kernel that measures how fast the machine is *now*.

Speed targets were set on another machine, and this one is shared: its speed varies with the
load of the minute. Each time figure of ``python -m benchmarks`` is therefore printed with the
calibrator's time measured right after it, and scaled by it to the reference machine:

    scaled = figure * REFERENCE_NS / calibrator_ns

The kernel is independent of cosim's code (so that optimising cosim never moves the
calibrator): one artery on a periodic domain of ``N`` cells, the first-order kinetic scheme of
Audusse, Bristeau and Perthame with the uniform index function
``chi(w) = 1 / (2 sqrt 3)`` on ``|w| <= sqrt 3``, the tube law ``P = beta (sqrt A - sqrt A0) / A0``
and no friction. The kinetic fluxes through a face are the moments of the half-Maxwellians

    M(A, u, xi) = A / c~ chi((xi - u) / c~),   c~^2 = beta sqrt(A) / (3 rho A0),

    F_A = int xi M,   F_Q = int xi^2 M   over xi > 0 (left state) and xi < 0 (right state),

which are closed-form polynomials of ``u -+ sqrt(3) c~``. Mass is conserved to round-off
(tested). Units SI.

``REFERENCE_NS`` is this kernel's time per cell-step on the machine the issue's targets came
from: the issue measured its own minimal kinetic kernel at 35-40 ns per cell-step on this
project's VM, "about 1.9x slower" than that machine; this kernel ran at ``HERE_IDLE_NS`` = 22.0 ns
on the same VM (2026-12-17, best of 200 runs, stable to 1 % over six measurements), so the
reference is ``HERE_IDLE_NS / 1.9``. The calibrator is best-of (like every figure), so a
figure measured on a loaded machine is scaled by a calibrator measured under the same load.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

HERE_IDLE_NS = 22.0         # measured on the project VM, see the module doc
SLOWER_THAN_REFERENCE = 1.9  # the issue's factor between the VM and the targets' machine
REFERENCE_NS = HERE_IDLE_NS / SLOWER_THAN_REFERENCE

RHO = 1060.0
SQRT3 = math.sqrt(3.0)


@njit(cache=True, fastmath=False)
def _half_moments(A, u, c, positive):
    """(int xi M, int xi^2 M) over xi > 0 (positive) or xi < 0 of the uniform Maxwellian."""
    lo = u - SQRT3 * c
    hi = u + SQRT3 * c
    if positive:
        lo = max(lo, 0.0)
        if hi <= lo:
            return 0.0, 0.0
    else:
        hi = min(hi, 0.0)
        if hi <= lo:
            return 0.0, 0.0
    density = A / (2.0 * SQRT3 * c)
    return (density * (hi * hi - lo * lo) / 2.0,
            density * (hi * hi * hi - lo * lo * lo) / 3.0)


@njit(cache=True, fastmath=False)
def kinetic_steps(A, Q, beta, A0, dx, dt, steps):
    """``steps`` first-order kinetic steps on a periodic domain, in place on ``A`` [m^2] and
    ``Q`` [m^3/s]. Returns the number of cell-steps."""
    n = A.shape[0]
    fa = np.empty(n)
    fq = np.empty(n)
    k = beta / (3.0 * RHO * A0)
    for _ in range(steps):
        for f in range(n):                      # face f between cells f-1 and f
            left = f - 1 if f > 0 else n - 1
            aL, aR = A[left], A[f]
            pa, pq = _half_moments(aL, Q[left] / aL, math.sqrt(k * math.sqrt(aL)), True)
            ma, mq = _half_moments(aR, Q[f] / aR, math.sqrt(k * math.sqrt(aR)), False)
            fa[f] = pa + ma
            fq[f] = pq + mq
        r = dt / dx
        for i in range(n):
            right = i + 1 if i < n - 1 else 0
            A[i] -= r * (fa[right] - fa[i])
            Q[i] -= r * (fq[right] - fq[i])
    return n * steps


def initial_state(n: int = 1000, dx: float = 1e-3):
    """A 4 mm artery (c0 about 5 m/s) at rest with a 5 % area bump in the middle, and its
    stable time step [s]."""
    A0 = math.pi * 0.004**2
    beta = 2 * RHO * 5.0**2 * math.sqrt(A0)
    x = (np.arange(n) + 0.5) * dx
    A = A0 * (1.0 + 0.05 * np.exp(-((x - x.mean()) / (20 * dx))**2))
    Q = np.zeros(n)
    c_max = math.sqrt(beta * math.sqrt(A.max()) / (3 * RHO * A0))
    dt = 0.5 * dx / (SQRT3 * c_max)
    return A, Q, beta, A0, dx, dt


def calibrator_ns(cells: int = 1000, steps: int = 100, repeats: int = 5) -> float:
    """The kernel's best time per cell-step [ns] over ``repeats`` runs, from a fresh state."""
    A, Q, beta, A0, dx, dt = initial_state(cells)
    kinetic_steps(A.copy(), Q.copy(), beta, A0, dx, dt, 1)          # compile or load
    best = math.inf
    for _ in range(repeats):
        a, q = A.copy(), Q.copy()
        t0 = time.perf_counter()
        n = kinetic_steps(a, q, beta, A0, dx, dt, steps)
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e9


if __name__ == "__main__":
    print(f"calibrator_kernel: {calibrator_ns(repeats=20):.2f} ns/cell-step")
