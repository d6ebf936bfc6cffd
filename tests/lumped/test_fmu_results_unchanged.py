"""The FMUs give, bit for bit, the results of the FMUs of commit 7b3220b (before the
hardening of issue 10): 12 runs (every model, FMI 2.0 and 3.0, stiff and paper parameter
sets, a resected lobe, step sizes from 1 ms to 2 s, directional derivatives every 37
steps). The reference tests/lumped/data/results_7b3220b.npz was written by ``_runs`` below
with the FMUs of that commit."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.lumped.runner import FMUInstance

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


def _run(path, params, inputs, outs) -> np.ndarray:
    with FMUInstance(path, parameters=params, inputs=inputs(0)) as f:
        rows = []
        for k, h in enumerate(STEPS):
            f.set(inputs(k))
            f.step(h)
            rows.append(f.get(*outs))
            if k % 37 == 0:
                ins = list(inputs(0))
                rows.append(f.directional(outs, ins, [1.0] * len(ins)))
    return np.concatenate([np.ravel(r) for r in rows])


@pytest.mark.parametrize("version", ("2.0", "3.0"))
@pytest.mark.parametrize("name", sorted(RUNS))
def test_results_are_bit_identical_to_before(fmu_path, name, version):
    model, params, inputs, outs = RUNS[name]
    got = _run(fmu_path(model, version), params, inputs, outs)
    ref = np.load(REFERENCE)[f"{name}-{version}"]
    assert got.shape == ref.shape
    assert np.array_equal(got.view(np.uint64), ref.view(np.uint64))
