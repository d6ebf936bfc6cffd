"""The FMUs' caches (issue 11): ``doStep`` reuses its propagator ``h phi1(h A)`` and the
directional derivative its Jacobian blocks while the step size and the parameters are
unchanged. Every way the parameters can change under the cache -- a reset with new values, a
serialized state of an instance with other parameters -- must give the analytic solution of
the new parameters (RCR: ``P_C(t) = P_inf + (P_C(t0) - P_inf) exp(-(t - t0)/(R_d C))``,
``P_inf = P_out + R_d Q_in``; feedthrough ``dP_in/dQ_in = R_p``), to 1e-12 relative.
"""
from __future__ import annotations

import numpy as np
import pytest

from cosim.fmi.instance import FMUInstance

VERSIONS = ("2.0", "3.0")
RCR = "Cosim.Terminals.RCR"
A = dict(R_p=1.2e7, R_d=1.08e8, C=1.0e-8, P_out=600.0, P_C_0=2000.0)
B = dict(R_p=3.0e7, R_d=2.0e8, C=2.5e-9, P_out=100.0, P_C_0=9000.0)
Q = 5.0e-6
H = 1e-3
RTOL = 1e-12


def p_c_exact(params, p_c0, t):
    """P_C after a time t from P_C = p_c0 with the inflow Q held."""
    p_inf = params["P_out"] + params["R_d"] * Q
    return p_inf + (p_c0 - p_inf) * np.exp(-t / (params["R_d"] * params["C"]))


def steps(fmu, n):
    for _ in range(n):
        fmu.step(H)


@pytest.mark.parametrize("version", VERSIONS)
def test_reset_with_new_parameters_gives_their_solution(fmu_path, version):
    with FMUInstance(fmu_path(RCR, version), parameters=A, inputs={"Q_in": Q}) as fmu:
        steps(fmu, 40)
        assert fmu.get("P_C")[0] == pytest.approx(p_c_exact(A, A["P_C_0"], 40 * H), rel=RTOL)
        assert fmu.directional(["P_in"], ["Q_in"], [1.0])[0] == pytest.approx(A["R_p"], rel=RTOL)
        fmu.reset(parameters=B, inputs={"Q_in": Q})
        steps(fmu, 40)
        assert fmu.get("P_C")[0] == pytest.approx(p_c_exact(B, B["P_C_0"], 40 * H), rel=RTOL)
        assert fmu.directional(["P_in"], ["Q_in"], [1.0])[0] == pytest.approx(B["R_p"], rel=RTOL)


@pytest.mark.parametrize("version", VERSIONS)
def test_state_with_other_parameters_gives_their_solution(fmu_path, version):
    """A state carries the parameters: restored into an instance that stepped with other ones,
    the next steps follow the state's parameters, and so does the feedthrough."""
    path = fmu_path(RCR, version)
    with FMUInstance(path, parameters=A, inputs={"Q_in": Q}) as a, \
            FMUInstance(path, parameters=B, inputs={"Q_in": Q}) as b:
        steps(b, 10)
        blob = b.serialize(b.get_state())
        steps(a, 25)                          # a's caches now hold A's propagator
        a.directional(["P_in"], ["Q_in"], [1.0])
        state = a.deserialize(blob, b.time)
        a.set_state(state)
        p_c0 = a.get("P_C")[0]
        assert p_c0 == pytest.approx(p_c_exact(B, B["P_C_0"], 10 * H), rel=RTOL)
        assert a.directional(["P_in"], ["Q_in"], [1.0])[0] == pytest.approx(B["R_p"], rel=RTOL)
        steps(a, 30)
        assert a.get("P_C")[0] == pytest.approx(p_c_exact(B, p_c0, 30 * H), rel=RTOL)
        a.free_state(state)


@pytest.mark.parametrize("version", VERSIONS)
def test_own_state_restores_its_outputs(fmu_path, version):
    """A state the instance took itself is restored as it was, outputs included (they are not
    recomputed): the outputs after the restore are those at the time of the state."""
    with FMUInstance(fmu_path(RCR, version), parameters=A, inputs={"Q_in": Q}) as fmu:
        steps(fmu, 5)
        before = fmu.get("P_in", "P_C", "der(P_C)")
        state = fmu.get_state()
        fmu.set({"Q_in": 3 * Q})
        steps(fmu, 7)
        assert not np.array_equal(fmu.get("P_in", "P_C", "der(P_C)"), before)
        fmu.set_state(state)
        np.testing.assert_array_equal(fmu.get("P_in", "P_C", "der(P_C)"), before)
        fmu.free_state(state)
