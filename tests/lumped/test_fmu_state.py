"""Verification 2 (FMU state): get state -> step -> set state -> step again gives identical
outputs; a serialized state restores the same run in another instance; reset reuses one."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.fmi.instance import FMUInstance

VERSIONS = ("2.0", "3.0")
LIVER = "Cosim.Organs.Liver"
OUT = ["P_t_1", "P_t_2", "Q_a", "Q_pv", "Q_v"]


def drive(fmu, n, k0=0):
    rows = []
    for k in range(k0, k0 + n):
        fmu.set({"P_a": 12000.0 + 2000.0 * np.sin(0.3 * k)})
        fmu.step(1e-3)
        rows.append(fmu.get(*OUT))
    return np.array(rows)


@pytest.mark.parametrize("version", VERSIONS)
def test_get_step_set_step_is_identical(fmu_path, version):
    with FMUInstance(fmu_path(LIVER, version), parameters={"P_t_1_0": 100.0}) as fmu:
        drive(fmu, 20)
        state = fmu.get_state()
        first = drive(fmu, 30, 20)
        fmu.set_state(state)
        again = drive(fmu, 30, 20)
        fmu.free_state(state)
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first[0], first[-1])  # the run did move


@pytest.mark.parametrize("version", VERSIONS)
def test_serialized_state_restores_in_another_instance(fmu_path, version):
    path = fmu_path(LIVER, version)
    with FMUInstance(path, parameters={"P_t_2_0": 900.0}) as a, \
            FMUInstance(path, parameters={"P_t_2_0": 900.0}) as b:
        drive(a, 15)
        state = a.get_state()
        blob = a.serialize(state)
        ref = drive(a, 25, 15)
        restored = b.deserialize(blob, state[1])
        b.set_state(restored)
        np.testing.assert_array_equal(drive(b, 25, 15), ref)


@pytest.mark.parametrize("version", VERSIONS)
def test_corrupted_serialized_state_is_an_error(fmu_path, version):
    from cosim.fmi.instance import FMUError

    with FMUInstance(fmu_path(LIVER, version)) as fmu:
        blob = bytearray(fmu.serialize(fmu.get_state()))
        with pytest.raises(FMUError, match="serialized state"):
            fmu.deserialize(bytes(blob[:-8]), 0.0)
        blob[0] ^= 0xFF
        with pytest.raises(FMUError, match="not a serialized state"):
            fmu.deserialize(bytes(blob), 0.0)


@pytest.mark.parametrize("version", VERSIONS)
def test_reset_reuses_the_instance(fmu_path, version):
    with FMUInstance(fmu_path("Cosim.Terminals.RCR", version), inputs={"Q_in": 1e-6}) as fmu:
        for _ in range(50):
            fmu.step(1e-3)
        first = fmu.get("P_in", "P_C")
        fmu.reset(inputs={"Q_in": 1e-6})
        assert fmu.get("P_C")[0] == 0.0
        for _ in range(50):
            fmu.step(1e-3)
        np.testing.assert_array_equal(fmu.get("P_in", "P_C"), first)
        fmu.reset(parameters={"R_d": 2e8}, inputs={"Q_in": 1e-6})
        for _ in range(50):
            fmu.step(1e-3)
        assert fmu.get("P_C")[0] != first[1]
