"""The integrator inside doStep (exponential Rosenbrock-Euler): second order on a nonlinear
model built from a new .mo file, exact on linear models (see test_fmu_rcr/test_fmu_liver).

Test model (tests/lumped/data/Extra): dV/dt = -k V^2, V(0) = V_0, whose solution is
V(t) = V_0/(1 + k V_0 t)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.lumped.build import build_fmus
from cosim.fmi.instance import FMUInstance

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def drain(tmp_path_factory):
    out = tmp_path_factory.mktemp("extra")
    paths = build_fmus(out, log=lambda m: None, mo_root=DATA, models=("Extra.QuadraticDrain",))
    return {p.parent.name: p for p in paths}


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_second_order_on_a_nonlinear_model(drain, version):
    k, v0, T = 2.0, 1.0, 1.0
    errors = []
    steps = [0.1, 0.05, 0.025, 0.0125]
    for h in steps:
        with FMUInstance(drain[version], parameters={"k": k, "V_0": v0}) as fmu:
            for _ in range(int(round(T / h))):
                fmu.step(h)
            errors.append(abs(fmu.get("V")[0] - v0 / (1 + k * v0 * T)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 1.9) & (orders < 2.1)), orders


def test_new_model_is_a_valid_fmu(drain):
    from fmpy.validation import validate_fmu

    for path in drain.values():
        assert validate_fmu(str(path)) == []
