"""The defects of issue 10, each reproduced through the FMI interface and now refused:
value references >= 0x80000000, foreign instance pointers, states of another model or
with injected values, a doStep at a wrong time, outputs that overflow, FMI 2.0 value
reference 0, getReal before initialization. Also: the serialized-state layout, the
nominal attributes, the documentation and licences inside each FMU."""
from __future__ import annotations

import ctypes
import struct
import zipfile
import zlib

import numpy as np
import pytest
from fmpy import extract, read_model_description

from cosim.lumped.build import MODELS
from cosim.fmi.instance import FMUError, FMUInstance

VERSIONS = ("2.0", "3.0")
RCR, RCRP, LIVER = "Cosim.Terminals.RCR", "Cosim.Terminals.RCRPressureInput", "Cosim.Organs.Liver"
BAD_VRS = (0x7FFFFFFF, 0x80000000, 0x80000001, 0xFFFFFFFE, 0xFFFFFFFF)


def _get(fmu, vrs):
    return fmu._call("getReal" if fmu.fmi_version == "2.0" else "getFloat64", list(vrs))


def _set(fmu, vrs, values):
    fmu._call("setReal" if fmu.fmi_version == "2.0" else "setFloat64", list(vrs), list(values))


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("vr", BAD_VRS)
def test_huge_value_references_are_errors(fmu_path, version, vr):
    with FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6}) as fmu:
        before = fmu.get("P_in", "P_C")
        with pytest.raises(FMUError, match=f"unknown value reference {vr}"):
            _get(fmu, [vr])
        with pytest.raises(FMUError, match=f"unknown value reference {vr}"):
            _set(fmu, [vr], [1e-323])
        with pytest.raises(FMUError, match="not an output, state or derivative"):
            fmu._call("getDirectionalDerivative", [vr], [fmu.vr["Q_in"]], [1.0])
        with pytest.raises(FMUError, match="not a parameter, input or state"):
            fmu._call("getDirectionalDerivative", [fmu.vr["P_in"]], [vr], [1.0])
        np.testing.assert_array_equal(fmu.get("P_in", "P_C"), before)
        fmu.step(1e-3)


@pytest.mark.parametrize("version", VERSIONS)
def test_huge_value_reference_before_initialization_does_not_skip_it(fmu_path, version, tmp_path):
    """The defect: setReal(0xFFFFFFFF, 1e-323) in Instantiated overwrote the mode field."""
    md = read_model_description(str(fmu_path(RCR, version)))
    unzip = extract(str(fmu_path(RCR, version)), unzipdir=str(tmp_path / "fmu"))
    from fmpy.fmi1 import FMICallException
    if version == "2.0":
        from fmpy.fmi2 import FMU2Slave as Slave
    else:
        from fmpy.fmi3 import FMU3Slave as Slave
    fmu = Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate(**({} if version == "2.0" else {"logMessage": lambda *a: None}))
    setter = fmu.setReal if version == "2.0" else fmu.setFloat64
    for vr in BAD_VRS:
        with pytest.raises(FMICallException):
            setter([vr], [1e-323])
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e-3)  # still not initialized
    with pytest.raises(FMICallException):  # no values before initialization mode
        (fmu.getReal if version == "2.0" else fmu.getFloat64)([md.modelVariables[0].valueReference])
    fmu.freeInstance()


def test_fmi2_has_no_value_reference_0(fmu_path):
    with FMUInstance(fmu_path(RCR, "2.0")) as fmu:
        with pytest.raises(FMUError, match="unknown value reference 0"):
            _get(fmu, [0])
    with FMUInstance(fmu_path(RCR, "3.0")) as fmu:
        fmu.step(0.25)
        assert _get(fmu, [0]) == [0.25]  # FMI 3.0: time


@pytest.mark.parametrize("version", VERSIONS)
def test_do_step_at_a_wrong_time_is_an_error_and_changes_nothing(fmu_path, version):
    with FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6}) as fmu, \
            FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6}) as ref:
        with pytest.raises(FMUError, match="differs from the FMU time"):
            fmu._call("doStep", 5.0, 1e-3)
        fmu.step(1e-3)
        ref.step(1e-3)
        np.testing.assert_array_equal(fmu.get("P_in", "P_C"), ref.get("P_in", "P_C"))


@pytest.mark.parametrize("version", VERSIONS)
def test_overflowing_output_is_an_error_not_inf(fmu_path, version):
    with FMUInstance(fmu_path(RCR, version)) as fmu:
        fmu.set({"Q_in": 1e300})  # finite: accepted, but P_in = R_p Q_in overflows
        with pytest.raises(FMUError, match="is not finite"):
            fmu.get("P_in")
        with pytest.raises(FMUError, match="not finite"):
            fmu.step(1e-3)
        fmu.set({"Q_in": 1e-6})
        fmu.step(1e-3)
        assert np.isfinite(fmu.get("P_in")[0])


@pytest.mark.parametrize("version", VERSIONS)
def test_foreign_instance_pointers_are_errors(fmu_path, version, tmp_path):
    unzip = extract(str(fmu_path(RCR, version)), unzipdir=str(tmp_path / "fmu"))
    platform = "linux64" if version == "2.0" else "x86_64-linux"
    lib = ctypes.CDLL(f"{unzip}/binaries/{platform}/Cosim_Terminals_RCR.so")
    p = f"fmi{version[0]}"
    buf = ctypes.create_string_buffer(4096)
    pointers = [None, 0x10, 0xFFF, ctypes.addressof(buf), ctypes.addressof(buf) + 1]
    for ptr in pointers:
        for name in ("ExitInitializationMode", "Terminate", "Reset"):
            f = getattr(lib, p + name)
            f.restype, f.argtypes = ctypes.c_int, [ctypes.c_void_p]
            assert f(ptr) == 3, (name, ptr)
        step = getattr(lib, p + "DoStep")
        step.restype = ctypes.c_int
        args = [ctypes.c_void_p(ptr), ctypes.c_double(0.0), ctypes.c_double(1e-3), ctypes.c_int(1)]
        assert step(*(args if version == "2.0" else args + [None] * 4)) == 3
        free = getattr(lib, p + "FreeInstance")
        free.restype, free.argtypes = None, [ctypes.c_void_p]
        free(ptr)  # ignored


# ---- serialized states ----

def _blob(fmu):
    state = fmu.get_state()
    data = bytearray(fmu.serialize(state))
    fmu.free_state(state)
    return data


def _reseal(blob: bytearray) -> bytes:
    blob[-4:] = struct.pack("<I", zlib.crc32(bytes(blob[:-4])))
    return bytes(blob)


@pytest.mark.parametrize("version", VERSIONS)
def test_serialized_state_layout_is_platform_independent(fmu_path, version):
    with FMUInstance(fmu_path(LIVER, version), parameters={"P_t_2_0": 900.0}) as fmu:
        fmu.step(0.01)
        blob = _blob(fmu)
        nv = len([v for v in fmu.md.modelVariables if v.valueReference > 0])
        assert len(blob) == 84 + 8 * nv
        magic, version_, size = struct.unpack_from("<8sII", blob, 0)
        assert (magic, version_, size) == (b"cosimST\0", 1, len(blob))
        assert blob[16:54].decode() == fmu.md.guid
        assert struct.unpack_from("<I", blob, 56)[0] == nv
        assert struct.unpack_from("<d", blob, 72)[0] == 0.01
        values = struct.unpack_from(f"<{nv}d", blob, 80)
        assert values[fmu.vr["P_t_2"] - 1] == fmu.get("P_t_2")[0]
        assert struct.unpack_from("<I", blob, len(blob) - 4)[0] == zlib.crc32(bytes(blob[:-4]))


@pytest.mark.parametrize("version", VERSIONS)
def test_state_of_another_model_is_refused(fmu_path, version):
    """The defect: an RCR state restored into RCRPressureInput gave Q_in = -6.06e-6 with OK."""
    with FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6}) as rcr, \
            FMUInstance(fmu_path(RCRP, version)) as rcrp:
        rcr.step(1e-3)
        blob = _blob(rcr)
        with pytest.raises(FMUError, match="not a serialized state of this model"):
            rcrp.deserialize(bytes(blob), 0.0)
        # an in-memory state of one FMU is not a state of the other either
        with pytest.raises(FMUError, match="not a state of this model"):
            rcrp.set_state(rcr.get_state())


@pytest.mark.parametrize("version", VERSIONS)
def test_injected_values_in_a_serialized_state_are_refused(fmu_path, version):
    with FMUInstance(fmu_path(LIVER, version)) as fmu:
        fmu.step(1e-3)
        blob = _blob(fmu)
        off = lambda name: 80 + 8 * (fmu.vr[name] - 1)  # noqa: E731
        cases = [("P_t_1", float("nan"), "value of P_t_1 in the state is not finite"),
                 ("C_l", -1.0, "parameter C_l = -1 is below its minimum 0"),
                 ("M_1", 0.5, "invalid parameters: M_1 + M_2 + M_3 must equal M"),
                 ("P_a", float("inf"), "value of P_a in the state is not finite")]
        for name, value, message in cases:
            bad = bytearray(blob)
            struct.pack_into("<d", bad, off(name), value)
            with pytest.raises(FMUError, match="checksum"):
                fmu.deserialize(bytes(bad), 0.0)  # without a new checksum: corrupted
            with pytest.raises(FMUError, match=message.replace("+", r"\+")):
                fmu.deserialize(_reseal(bad), 0.0)
        bad = bytearray(blob)
        struct.pack_into("<I", bad, 8, 2)
        with pytest.raises(FMUError, match="format version 2"):
            fmu.deserialize(_reseal(bad), 0.0)
        fmu.step(1e-3)  # still usable
        state = fmu.deserialize(bytes(blob), 1e-3)  # the untouched bytes restore
        fmu.set_state(state)
        fmu.free_state(state)


# ---- metadata ----

@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_nominal_documentation_and_licences(fmu_path, model, version, tmp_path):
    path = fmu_path(model, version)
    md = read_model_description(str(path))
    for v in md.modelVariables:
        if v.causality == "independent" or v.name.startswith("der("):
            continue
        assert v.nominal is not None and float(v.nominal) > 0, v.name
    states = [v for v in md.modelVariables
              if any(d.name == f"der({v.name})" for d in md.modelVariables)]
    if states and version == "2.0":  # the attribute equals what the ME solver is told
        from fmpy.fmi2 import FMU2Model

        me = FMU2Model(guid=md.guid, unzipDirectory=extract(str(path), unzipdir=str(tmp_path / "me")),
                       modelIdentifier=md.modelExchange.modelIdentifier)
        me.instantiate()
        nominals = (ctypes.c_double * len(states))()
        assert me.getNominalsOfContinuousStates(nominals, len(states)) == 0
        assert list(nominals) == [float(v.nominal) for v in states]
        me.freeInstance()
    names = set(zipfile.ZipFile(path).namelist())
    for f in ("documentation/index.html", "documentation/licenses/license.txt",
              "documentation/licenses/Apache-2.0.txt", "documentation/licenses/MIT-0.txt",
              "documentation/licenses/BSD-2-Clause-FMI.txt"):
        assert f in names
    page = zipfile.ZipFile(path).read("documentation/index.html").decode()
    for v in md.modelVariables:
        if v.causality != "independent":
            assert f"<td>{v.name}</td>" in page
    assert "Redistribution and use in source and binary forms" in zipfile.ZipFile(path).read(
        "documentation/licenses/BSD-2-Clause-FMI.txt").decode()
