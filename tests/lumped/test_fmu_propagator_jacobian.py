"""The Jacobian blocks the runtime keeps between calls (``jac_xu``, ``jac_gu``,
``cosim/lumped/c/cosim_core.c``): the directional derivatives of several ports after one update cost one evaluation, and a step
at the same values reuses the block ``df/dx``. Kept blocks must never be stale, and asking for
derivatives must never change a result.

For every shipped model with states, FMI 2.0 and 3.0: after each way the values can change
(an input set, a step, a step rolled back to an FMU state of the instance itself, a reset),
the outputs' derivatives with respect to the inputs alone (``dg/du``, kept apart: what the
ports ask for after a step), then every derivative of the outputs and derivatives with respect
to the inputs and states, match the symbolic Jacobian (CasADi, evaluated in Python at the FMU's current states and inputs) to
``RTOL`` of the block's largest entry; and an instance that asks for all of them between its
steps ends with the same bits as one that does not."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cosim.core import resources
from cosim.fmi.instance import FMUInstance
from cosim.lumped.build import MODELS
from cosim.lumped.closed_loop import load
from tests.lumped.test_fmu_propagator_accuracy import _level

RTOL = 1e-12
H = 1.0 / 7000.0



@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
@pytest.mark.parametrize("class_name", MODELS)
def test_kept_jacobian_blocks_are_never_stale(class_name, version):
    model = load(class_name)
    if not model.states:
        pytest.skip(f"{class_name} has no states")
    x, u = model.x, model.u
    outs = ca.vertcat(model.out, model.ode)
    jac = ca.Function("J", [x, u, model.p], [ca.densify(ca.jacobian(outs, ca.vertcat(u, x)))])
    p = np.array([float(v.start) for v in model.parameters])
    states = [v.name for v in model.states]
    inputs = [v.name for v in model.inputs]
    level = np.array([_level(v.name, float(v.start)) for v in model.inputs])
    path = resources.fmus() / version / f"{class_name.replace('.', '_')}.fmu"
    with FMUInstance(path) as fmu, FMUInstance(path) as quiet:
        ders = {d.variable.derivative.name: d.variable.name for d in fmu.md.derivatives}
        unknowns = [v.name for v in model.outputs] + [ders[st] for st in states]
        knowns = inputs + states

        def check(when: str) -> None:
            xs, us = fmu.get(*states), fmu.get(*inputs) if inputs else np.zeros(0)
            want = np.array(jac(xs, us, p))
            scale = max(np.abs(want).max(), np.finfo(float).tiny)
            if inputs and model.outputs:   # first the outputs' feedthrough alone (dg/du) ...
                ny = len(model.outputs)
                got = np.column_stack([fmu.directional(unknowns[:ny], [k], [1.0])
                                       for k in inputs])
                err = np.abs(got - want[:ny, :len(inputs)]).max() / scale
                assert err <= RTOL, f"{class_name} {version}, {when}: dg/du off by {err:.2e}"
            # ... then every block (with respect to inputs and states)
            got = np.column_stack([fmu.directional(unknowns, [k], [1.0]) for k in knowns])
            err = np.abs(got - want).max() / scale
            assert err <= RTOL, f"{class_name} {version}, {when}: off by {err:.2e} of the largest"

        def both(action) -> None:
            action(fmu)
            action(quiet)
            got, want = fmu.get(*(states + unknowns)), quiet.get(*(states + unknowns))
            assert np.array_equal(got.view(np.int64), want.view(np.int64)), \
                f"{class_name} {version}: asking for derivatives changed the results"

        for k in range(12):
            u_k = level * (1.0 + 0.05 * np.sin(k + np.arange(level.size)))
            both(lambda f: f.set(dict(zip(inputs, u_k))))
            check(f"inputs set (round {k})")
            both(lambda f: f.step(H))
            check(f"after a step (round {k})")
            s, sq = fmu.get_state(), quiet.get_state()
            both(lambda f: f.set(dict(zip(inputs, 1.01 * u_k))))
            both(lambda f: f.step(H))
            check(f"a trial step (round {k})")
            fmu.set_state(s)
            quiet.set_state(sq)
            fmu.free_state(s)
            quiet.free_state(sq)
            check(f"rolled back (round {k})")
            both(lambda f: f.step(H))        # a step right after the derivatives, no input set
            check(f"a step without new inputs (round {k})")
        both(lambda f: f.reset(inputs=dict(zip(inputs, level))))
        check("after a reset")
        both(lambda f: f.step(H))
