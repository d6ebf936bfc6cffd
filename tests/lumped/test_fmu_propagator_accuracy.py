"""The FMU runtime's step is accurate to round-off on a stiff, badly scaled model: the Heart.

The runtime (``cosim/lumped/c/cosim_core.c``) steps ``x_{n+1} = x_n + Phi f(x_n)`` with
``Phi = h phi1(h A)``, ``A = df/dx`` (exponential Euler). The Heart's states mix volumes [m^3] and
pressures [Pa], so ``||h A||_1`` reaches 1e5-1e6 in systole although its spectral radius stays
below 0.1: scaling and squaring on ``h A`` as it stands took 16-21 squarings and lost about
1e-10 of ``Phi`` (relative, in the balanced norm, against a 40-digit reference). The runtime
balances ``h A`` by powers of 2 first (exact), after which no squaring is needed.

The reference here is independent of the runtime's code: ``A`` from the symbolic model
(CasADi), balanced by SciPy's ``matrix_balance`` (another implementation, exact by powers of 2),
``phi1`` from ``scipy.linalg.expm`` of the augmented matrix ``[[B, h I], [0, 0]]``. Each
increment ``Phi f`` of the FMU must match it to ``TOL`` of the increment's largest entry in the
balanced units (``D^-1 Phi f``), beyond the rounding of ``x + Phi f`` itself. The FMUs built
before the balancing missed it by 4e-13 (their ``Phi`` was off by up to 1.4e-10 in that norm
against a 40-digit mpmath reference; the balanced one by 4e-16); the balanced runtime's
increments are within the rounding everywhere."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import scipy.linalg as sl

from cosim.core import resources
from cosim.fmi.instance import FMUInstance
from cosim.lumped.closed_loop import load

TOL = 1e-14
EPS = np.finfo(float).eps
H = 1.0 / 7000.0        # the closed loop's vessel step [s]


def _phi(A: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``h phi1(h A)`` and the balancing scales ``d`` (``B = D^-1 h A D``)."""
    n = A.shape[0]
    B, (d, _) = sl.matrix_balance(h * A, permute=False, separate=True)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:] = B, h * np.eye(n)
    return d[:, None] * sl.expm(M)[:n, n:] / d[None, :], d


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_heart_step_matches_the_exponential_euler_reference(version):
    model = load("Cosim.Organs.Heart")
    jac = ca.Function("dfdx", [model.x, model.u, model.p], [ca.jacobian(model.ode, model.x)])
    p = np.array([float(v.start) for v in model.parameters])
    states = [v.name for v in model.states]
    inputs = [v.name for v in model.inputs]
    path = resources.fmus() / version / "Cosim_Organs_Heart.fmu"
    with FMUInstance(path) as fmu:
        ders = {d.variable.derivative.name: d.variable.name for d in fmu.md.derivatives}
        u = fmu.get(*inputs)
        worst = 0.0
        for k in range(2400):          # 0.34 s: diastole, then through systole
            x = fmu.get(*states)
            f = fmu.get(*(ders[s] for s in states))
            fmu.step(H)
            if k % 60:
                continue
            phi, d = _phi(np.array(jac(x, u, p)), H)
            want = phi @ f
            x1 = fmu.get(*states)
            # the rounding of x + dx (in the FMU) and of x1 - x (here) is not the propagator's
            rounding = 2 * EPS * (np.abs(x) + np.abs(x1))
            err = np.maximum(np.abs(x1 - x - want) - rounding, 0.0)
            worst = max(worst, (err / d).max() / np.abs(want / d).max())
    assert worst <= TOL, f"{version}: increment off by {worst:.2e} of its size (allowed {TOL:g})"
