"""The FMU runtime's step is accurate to round-off on every shipped model, the stiff, badly scaled
Heart included, on each of the runtime's paths.

The runtime (``cosim/lumped/c/cosim_core.c``) steps ``x_{n+1} = x_n + Phi f(x_n)`` with
``Phi = h phi1(h A)``, ``A = df/dx`` (exponential Euler). For a model whose ``df/dx`` depends on
the state or the inputs it forms the vector ``Phi f`` alone, by the Taylor series of ``phi1`` on
``B = D^-1 h A D`` stopped by a bound of its tail (``phi_series``), ``D`` the states' nominal
scales (powers of 2), times a balancing of ``B`` when ``||B||_1 > 1/2`` with them; if ``B`` is still
larger, the matrix ``Phi`` by scaling and squaring (``phi_pade``), as for every model whose
``df/dx`` is constant. The Heart's states mix volumes [m^3] and pressures [Pa]: ``||h A||_1``
reaches 1e5-1e6 in systole although its spectral radius stays below 0.1.

The reference here is independent of the runtime's code: ``A`` from the symbolic model (CasADi),
balanced by SciPy's ``matrix_balance`` (another implementation, exact by powers of 2), ``phi1``
from ``scipy.linalg.expm`` of the augmented matrix ``[[B, h I], [0, 0]]``. Each increment
``Phi f`` of the FMU must match it to ``TOL`` of the increment's largest entry in the balanced
units (``D^-1 Phi f``), beyond the rounding of ``x + Phi f`` itself. The steps run at the closed
loop's vessel step and at 7x and 70x it, with inputs that vary at every step: on the Heart that
takes the series with the nominal scales, the series after a balancing (``||B||_1`` with the
nominal scales up to 0.6 in systole), and the matrix (a spectral radius of ``h A`` above 1/2,
where no diagonal scaling brings ``||B||_1`` below 1/2); the test checks that each case occurs.
This end-to-end check resolves an error down to the rounding of ``x`` itself (``eps |x|``); the
propagator alone, on chosen non-normal and stiff matrices against a 60-digit reference, is
checked to 2e-15 by ``test_fmu_propagator_series.py``.
The FMUs built before the balancing missed by 4e-13 (their ``Phi`` was off by up to 1.4e-10 in
that norm against a 40-digit mpmath reference)."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import scipy.linalg as sl

from cosim.core import resources
from cosim.fmi.instance import FMUInstance
from cosim.lumped.build import MODELS
from cosim.lumped.closed_loop import load
from cosim.lumped.codegen import nominal_states

TOL = 1e-14
EPS = np.finfo(float).eps
H = 1.0 / 7000.0        # the closed loop's vessel step [s]
STEPS = [H] * 2400 + [7 * H] * 300 + [70 * H] * 120
SERIES_NU = 0.5         # cosim_core.c: CM_SERIES_NU


def _phi(A: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``h phi1(h A)`` and the balancing scales ``d`` (``B = D^-1 h A D``)."""
    n = A.shape[0]
    B, (d, _) = sl.matrix_balance(h * A, permute=False, separate=True)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:] = B, h * np.eye(n)
    return d[:, None] * sl.expm(M)[:n, n:] / d[None, :], d


def _nominal_scales(model) -> np.ndarray:
    """The runtime's ``D`` before balancing: the power of 2 nearest each nominal value."""
    m, e = np.frexp(nominal_states(model))
    return np.ldexp(1.0, np.clip(e - (m < np.sqrt(0.5)), -256, 256))


def _level(name: str, start: float) -> float:
    """An input's level: its start value, or a typical flow [m3/s] or pressure [Pa]."""
    if start != 0.0:
        return start
    return 1e-6 if name.startswith("Q") else 1e4 if name.startswith("P") else 1e-2


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
@pytest.mark.parametrize("class_name", MODELS)
def test_step_matches_the_exponential_euler_reference(class_name, version):
    model = load(class_name)
    if not model.states:
        pytest.skip(f"{class_name} has no states")
    jac = ca.Function("dfdx", [model.x, model.u, model.p], [ca.jacobian(model.ode, model.x)])
    p = np.array([float(v.start) for v in model.parameters])
    dn = _nominal_scales(model)
    states = [v.name for v in model.states]
    inputs = [v.name for v in model.inputs]
    level = [_level(v.name, float(v.start)) for v in model.inputs]
    path = resources.fmus() / version / f"{class_name.replace('.', '_')}.fmu"
    worst, cases = 0.0, {"series": 0, "balanced": 0, "matrix": 0}
    with FMUInstance(path) as fmu:
        ders = {d.variable.derivative.name: d.variable.name for d in fmu.md.derivatives}
        for k, h in enumerate(STEPS):
            u = np.array([lv * (1.0 + 0.05 * np.sin(2 * np.pi * k / 97 + j))
                          for j, lv in enumerate(level)])
            fmu.set(dict(zip(inputs, u)))
            x = fmu.get(*states)
            f = fmu.get(*(ders[s] for s in states))
            fmu.step(h)
            if k % (60 if k < 2400 else 20):
                continue
            A = np.array(jac(x, u, p))
            nu_nominal = np.abs(h * A * dn[None, :] / dn[:, None]).sum(axis=0).max()
            rho = np.abs(np.linalg.eigvals(h * A)).max()
            cases["series" if nu_nominal <= SERIES_NU else
                  "matrix" if rho > SERIES_NU else "balanced"] += 1
            phi, d = _phi(A, h)
            want = phi @ f
            x1 = fmu.get(*states)
            # the rounding of x + dx (in the FMU) and of x1 - x (here) is not the propagator's
            rounding = 2 * EPS * (np.abs(x) + np.abs(x1))
            err = np.maximum(np.abs(x1 - x - want) - rounding, 0.0)
            size = np.abs(want / d).max()
            if size > 0:
                worst = max(worst, (err / d).max() / size)
    assert worst <= TOL, (f"{class_name} {version}: increment off by {worst:.2e} of its size "
                          f"(allowed {TOL:g}); steps checked per case {cases}")
    if class_name == "Cosim.Organs.Heart":
        assert min(cases.values()) > 0, f"a case of the runtime is not exercised: {cases}"
