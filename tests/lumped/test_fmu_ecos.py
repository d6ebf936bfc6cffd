"""Verification 3: the same FMUs run in another tool, Ecos (``ecospy``), and give the same
results as in fmpy. This is the proof that the models can be exported to other tools.

Ecos needs Debian's ``libtbb12`` (``apt-get install -y libtbb12``).
"""
from __future__ import annotations

import numpy as np
import pytest

from cosim.fmi.instance import FMUInstance

VERSIONS = ("2.0", "3.0")


def _ecospy():
    try:
        import ecospy
    except (ImportError, OSError) as e:  # OSError: libtbb12 missing
        pytest.fail(f"ecospy cannot be loaded ({e}); install it with the test extras and "
                    "Debian's libtbb12")
    return ecospy


def ecos_run(path, instance, params, inputs_per_step, outputs, h):
    ecospy = _ecospy()
    structure = ecospy.EcosSimulationStructure()
    structure.add_model(instance, str(path))
    structure.add_parameter_set("set", {f"{instance}::{k}": float(v) for k, v in params.items()})
    rows = []
    with ecospy.EcosSimulation(structure=structure, step_size=h) as sim:
        sim.init(parameter_set="set")
        for u in inputs_per_step:
            for k, v in u.items():
                sim.set_real(f"{instance}::{k}", float(v))
            sim.step(1)
            rows.append([sim.get_real(f"{instance}::{o}") for o in outputs])
        sim.terminate()
    return np.array(rows)


def fmpy_run(path, params, inputs_per_step, outputs, h):
    with FMUInstance(path, parameters=params, inputs=inputs_per_step[0]) as fmu:
        rows = []
        for u in inputs_per_step:
            fmu.set(u)
            fmu.step(h)
            rows.append(fmu.get(*outputs))
    return np.array(rows)


@pytest.mark.parametrize("version", VERSIONS)
def test_liver_in_ecos_equals_fmpy(fmu_path, version):
    path = fmu_path("Cosim.Organs.Liver", version)
    params = {"C_l": 2.7e-8, "P_t_1_0": 0.0, "P_t_2_0": 800.0, "P_t_3_0": 2500.0,
              "M": 1.35, "M_3": 0.0}  # with a resected lobe
    inputs = [{"P_a": 12000.0 + 4000.0 * np.sin(2 * np.pi * k / 100), "P_pv": 1000.0,
               "P_v": 450.0} for k in range(300)]
    outputs = ["P_t_1", "P_t_2", "P_t_3", "Q_a", "Q_pv", "Q_v", "Q_a_3"]
    ours = fmpy_run(path, params, inputs, outputs, 1e-3)
    theirs = ecos_run(path, "liver", params, inputs, outputs, 1e-3)
    np.testing.assert_allclose(theirs, ours, rtol=1e-12, atol=0)
    assert np.all(theirs[:, -1] == 0.0)


@pytest.mark.parametrize("version", VERSIONS)
def test_rcr_in_ecos_equals_fmpy(fmu_path, version):
    path = fmu_path("Cosim.Terminals.RCR", version)
    params = {"R_p": 1.0e6, "R_d": 9.0e6, "C": 1.0e-12, "P_C_0": 300.0}  # stiff: R_p C = 1e-6 s
    inputs = [{"Q_in": 1e-6 * (1 + np.cos(k / 7))} for k in range(200)]
    ours = fmpy_run(path, params, inputs, ["P_in", "P_C"], 1e-3)
    theirs = ecos_run(path, "rcr", params, inputs, ["P_in", "P_C"], 1e-3)
    np.testing.assert_allclose(theirs, ours, rtol=1e-12, atol=0)


CLOSED_LOOP_MODELS = ("Cosim.Organs.Heart", "Cosim.Organs.Splanchnic",
                      "Cosim.Organs.LiverPortalFlow", "Cosim.Organs.SystemicBeds",
                      "Cosim.Terminals.RCRVenous")


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", CLOSED_LOOP_MODELS)
def test_the_closed_loop_models_in_ecos_equal_fmpy(fmu_path, model, version):
    """The 0-D models of the closed loop (issue 15) in Ecos: their inputs at their start values
    with a 10 % oscillation, 600 steps of 1 ms (the heart through more than half a beat: both
    valves open and close), every output equal to fmpy's to round-off."""
    from fmpy import read_model_description
    path = fmu_path(model, version)
    md = read_model_description(str(path))
    real = {"Real", "Float64"}
    inputs = {v.name: float(v.start) for v in md.modelVariables
              if v.causality == "input" and v.type in real}
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type in real]
    assert inputs and outputs
    steps = [{k: x * (1 + 0.1 * np.sin(2 * np.pi * i / 250)) for k, x in inputs.items()}
             for i in range(600)]
    ours = fmpy_run(path, {}, steps, outputs, 1e-3)
    theirs = ecos_run(path, "m", {}, steps, outputs, 1e-3)
    assert np.all(np.isfinite(ours))
    np.testing.assert_allclose(theirs, ours, rtol=1e-12, atol=1e-300)
