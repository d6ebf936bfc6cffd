"""cosim's one FMI layer (cosim.fmi): the Stepper's C calls give the same numbers as the named
calls, its failures carry the FMU's message, the compiled loop's function addresses are the
binary's, the build checks each FMU through the layer, and the benchmark's Python stepping runs
through it."""
from __future__ import annotations

import ctypes
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim.core.errors import InputError
from cosim.fmi import archive
from cosim.fmi.fmu import FMUComponent
from cosim.fmi.functions import C_NAMES, FMI2, FMI3, FN_SLOTS
from cosim.fmi.instance import FMUError, FMUInstance
from cosim.lumped.build import check_fmu
from cosim.lumped.errors import BuildError

VERSIONS = ("2.0", "3.0")
RCR = "Cosim.Terminals.RCR"
LIVER = "Cosim.Organs.Liver"


@pytest.mark.parametrize("version", VERSIONS)
def test_the_stepper_gives_the_named_calls_numbers_bit_for_bit(fmu_path, version):
    path = fmu_path(LIVER, version)
    outputs = ("Q_a", "Q_pv", "Q_v", "P_t_1", "P_t_2", "P_t_3")
    pressures = {"P_a": 12000.0, "P_pv": 1000.0, "P_v": 450.0}
    with FMUInstance(path, inputs=pressures) as named, \
            FMUInstance(path, inputs=pressures) as fast:
        stepper = fast.stepper(("P_a", "P_pv"), outputs)
        assert np.array_equal(stepper.outputs(), named.get(*outputs))
        h = 1e-3
        for k in range(200):
            u = (12000.0 + 2000.0 * (k % 100 < 30), 1000.0 + k)
            named.set({"P_a": u[0], "P_pv": u[1]})
            named.step(h)
            y = stepper(u, k * h, h)
            assert np.array_equal(y, named.get(*outputs)), k


@pytest.mark.parametrize("version", VERSIONS)
def test_a_refused_step_raises_with_the_fmus_message(fmu_path, version):
    with FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6}) as fmu:
        stepper = fmu.stepper(("Q_in",), ("P_in",))
        stepper((1e-6,), 0.0, 1e-3)
        with pytest.raises(FMUError, match="communication point 0 differs") as e:
            stepper.do_step(0.0, 1e-3)           # the FMU is at t = 1e-3
        assert e.value.messages


@pytest.mark.parametrize("version", VERSIONS)
def test_the_function_addresses_are_the_binarys_functions(fmu_path, version):
    path = fmu_path(RCR, version)
    with FMUInstance(path, inputs={"Q_in": 1e-6}) as fmu:
        fn = fmu.function_addresses()
        assert fn.shape == (FN_SLOTS,) and fmu.version == (FMI2 if version == "2.0" else FMI3)
        (binary,) = (Path(fmu._dir) / "binaries").rglob("*.so")   # the native build's
        lib = ctypes.CDLL(str(binary))
        for k, name in enumerate(C_NAMES[fmu.version]):
            assert fn[k] == ctypes.cast(getattr(lib, name), ctypes.c_void_p).value, name
        assert fmu.address != 0
    comp = FMUComponent(path, "rcr")
    comp.start(0.0, {"Q_in": 1e-6})
    try:
        code, fn, inst = comp.addresses()
        assert code == comp.instance.version and inst == comp.instance.address
        assert np.array_equal(fn, comp.instance.function_addresses())
    finally:
        comp.close()


def test_the_archive_checks_name_the_file(tmp_path):
    bad = tmp_path / "bad.fmu"
    bad.write_text("not a zip")
    with pytest.raises(InputError, match="bad.fmu: not an FMU: the file is not a zip archive"):
        archive.check_archive(bad, archive.input_error(bad))
    evil = tmp_path / "evil.fmu"
    with zipfile.ZipFile(evil, "w") as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
        z.writestr("../outside.txt", "x")
    with pytest.raises(InputError, match="unsafe path in the archive") as e:
        archive.check_archive(evil, archive.input_error(evil))
    assert e.value.value == "../outside.txt"


@pytest.mark.parametrize("version", VERSIONS)
def test_the_build_check_refuses_an_fmu_whose_binary_does_not_load(fmu_path, version, tmp_path):
    good = fmu_path(RCR, version)
    check_fmu(good, RCR)                          # a built FMU passes
    broken = tmp_path / good.name
    with zipfile.ZipFile(good) as zin, zipfile.ZipFile(broken, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename.startswith("binaries/") and item.filename.endswith(".so"):
                data = b"\x7fELF broken"
            zout.writestr(item, data)
    with pytest.raises(BuildError, match=f"{RCR}: the built FMU .* fails cosim's check"):
        check_fmu(broken, RCR)


def test_the_python_step_benchmark_steps_through_the_layer(fmu_path):
    from benchmarks.fmu_python import step_cost

    step, cycle = step_cost(fmu_path(RCR, "2.0"), n=50)
    assert math.isfinite(step) and math.isfinite(cycle) and step > 0 and cycle > 0


@pytest.mark.parametrize("version", VERSIONS)
def test_a_closed_instance_refuses_every_call(fmu_path, version):
    """After close() the C memory is freed: the named calls, the stepper and the address
    raise FMUError instead of calling into it."""
    fmu = FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6})
    stepper = fmu.stepper(("Q_in",), ("P_in",))
    fmu.close()
    for call in (lambda: fmu.step(1e-3), lambda: fmu.get("P_in"), lambda: fmu.address,
                 lambda: stepper((1e-6,), 0.0, 1e-3), stepper.outputs):
        with pytest.raises(FMUError, match="is closed"):
            call()
