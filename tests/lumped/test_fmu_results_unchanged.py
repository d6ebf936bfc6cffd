"""The FMUs give the results of the FMUs of commit 7b3220b (before the hardening of issue 10)
to round-off: 12 runs (every model, FMI 2.0 and 3.0, stiff and paper parameter sets, a resected
lobe, step sizes from 1 ms to 2 s, directional derivatives every 37 steps). The reference
tests/lumped/data/results_7b3220b.npz was written by ``_runs`` below with the FMUs of that
commit.

Until issue 11 the results were bit-identical. Since then ``doStep`` reuses its propagator
``Phi = h phi1(h A)``, computed once per step size as a matrix (the top-right block of
``expm([[hA, hI], [0, 0]])``), where 7b3220b computed the vector ``h phi1(h A) f`` from the
exponential of a matrix augmented with each step's ``f``: the same exact solution, rounded
differently. Tolerance: ``TOL`` = 1e-14 of each variable's scale (its largest magnitude over the
run), about 50 units in the last place; measured at most 4.5e-16. A derivative ``der(x)`` is
compared on the scale of the terms it is the difference of, ``|d der(x)/dx| * scale(x)``: in
the stiff RCR (time constant 9 us, steps of 1 ms and more) it is the difference of two flows
and, in the steady state after each step, rounding noise around zero (measured 4e-10 Pa/s, the
effect of one unit in the last place of ``P_C``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.fmi.instance import FMUInstance

REFERENCE = Path(__file__).parent / "data" / "results_7b3220b.npz"
STEPS = [1e-3] * 300 + [5e-3] * 50 + [0.1] * 20 + [2.0] * 5
RUNS = {
    "rcr-stiff": ("Cosim.Terminals.RCR", {"R_p": 1e6, "R_d": 9e6, "C": 1e-12, "P_C_0": 300.0},
                  lambda k: {"Q_in": 1e-6 * (1 + np.cos(k / 7))}, ["P_in", "P_C", "der(P_C)"]),
    "rcr-paper": ("Cosim.Terminals.RCR", {"R_p": 1.92e8, "R_d": 1.728e9, "C": 4e-10},
                  lambda k: {"Q_in": 6e-6 * np.sin(k / 13) ** 2}, ["P_in", "P_C"]),
    "rcrp": ("Cosim.Terminals.RCRPressureInput", {"P_C_0": 1000.0},
             lambda k: {"P_in": 12000 + 3000 * np.sin(k / 9)}, ["Q_in", "P_C"]),
    "res": ("Cosim.Terminals.Resistance", {"R": 3e8}, lambda k: {"Q_in": 1e-6 * k}, ["P_in"]),
    "liver-res": ("Cosim.Organs.Liver", {"C_l": 2.7e-8, "P_t_1_0": 0.0, "P_t_2_0": 800.0,
                                         "P_t_3_0": 2500.0, "M": 1.35, "M_3": 0.0},
                  lambda k: {"P_a": 12000.0 + 4000.0 * np.sin(2 * np.pi * k / 100),
                             "P_pv": 1000.0, "P_v": 450.0},
                  ["P_t_1", "P_t_2", "P_t_3", "Q_a", "Q_pv", "Q_v", "Q_a_3", "der(P_t_1)"]),
    "liver": ("Cosim.Organs.Liver", {},
              lambda k: {"P_a": 12000.0 + 2000.0 * (k % 100 < 30), "P_pv": 1000.0 + k,
                         "P_v": 450.0},
              ["P_t_1", "Q_a", "Q_pv", "Q_v", "Q_v_1"]),
}


TOL = 1e-14


def _run(path, params, inputs, outs) -> np.ndarray:
    """Rows of the outputs after each step, and of their directional derivatives with respect
    to all inputs every 37 steps."""
    with FMUInstance(path, parameters=params, inputs=inputs(0)) as f:
        rows = []
        for k, h in enumerate(STEPS):
            f.set(inputs(k))
            f.step(h)
            rows.append(f.get(*outs))
            if k % 37 == 0:
                ins = list(inputs(0))
                rows.append(f.directional(outs, ins, [1.0] * len(ins)))
    return np.array(rows)


def _scales(path, params, inputs, outs, rows) -> np.ndarray:
    """The scale of each output column: its largest magnitude; for der(x), also
    |d der(x)/dx| times the largest magnitude of x over the run."""
    scale = np.abs(rows).max(axis=0)
    with FMUInstance(path, parameters=params, inputs=inputs(0)) as f:
        f.step(1e-3)
        for j, name in enumerate(outs):
            if name.startswith("der(") and name[4:-1] in outs:
                x = name[4:-1]
                sens = abs(float(f.directional([name], [x], [1.0])[0]))
                scale[j] = max(scale[j], sens * np.abs(rows[:, outs.index(x)]).max())
    return scale


@pytest.mark.parametrize("version", ("2.0", "3.0"))
@pytest.mark.parametrize("name", sorted(RUNS))
def test_results_equal_the_reference_to_round_off(fmu_path, name, version):
    model, params, inputs, outs = RUNS[name]
    path = fmu_path(model, version)
    got = _run(path, params, inputs, outs)
    ref = np.load(REFERENCE)[f"{name}-{version}"].reshape(-1, len(outs))
    assert got.shape == ref.shape
    scale = _scales(path, params, inputs, outs, ref)
    err = np.abs(got - ref).max(axis=0)
    assert np.all(err <= TOL * scale), dict(zip(outs, err / scale))
