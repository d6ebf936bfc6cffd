"""Calls that the FMI standard does not allow, refused by cosim's FMUs with a message that says
what is wrong: a communication step of 0 (FMI 3.0: ``communicationStepSize`` must be > 0; FMI
2.0 as well, as its reference implementations do), an instance name that is NULL or blank (FMI
2.0: "It is not allowed to provide a null pointer and this string must be non-empty"; the same
rule for FMI 3.0), and serialized states whose size or header do not fit the model."""
from __future__ import annotations

import ctypes
import struct
import zlib

import pytest
from fmpy import extract

from cosim.fmi.instance import FMUError, FMUInstance

VERSIONS = ("2.0", "3.0")
RCR = "Cosim.Terminals.RCR"


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("h", [0.0, -0.0, -1e-3, float("nan"), float("inf")])
def test_do_step_needs_a_positive_finite_step(fmu_path, version, h):
    with FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6}, logging=True) as fmu:
        fmu.step(1e-3)
        p = fmu.get("P_in")[0]
        with pytest.raises(FMUError, match="communication step size .*FMI requires a finite "
                                           "step > 0"):
            fmu.step(h)
        assert fmu.get("P_in")[0] == p          # nothing changed
        fmu.step(1e-3)                          # and the instance goes on


def _lib(fmu_path, version, tmp_path):
    unzip = extract(str(fmu_path(RCR, version)), unzipdir=str(tmp_path / "fmu"))
    folder = "linux64" if version == "2.0" else "x86_64-linux"
    return ctypes.CDLL(f"{unzip}/binaries/{folder}/Cosim_Terminals_RCR.so")


FMI2_LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int,
                               ctypes.c_char_p, ctypes.c_char_p)
FMI3_LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p,
                               ctypes.c_char_p)


class _Fmi2Callbacks(ctypes.Structure):
    _fields_ = [("logger", FMI2_LOGGER), ("allocateMemory", ctypes.c_void_p),
                ("freeMemory", ctypes.c_void_p), ("stepFinished", ctypes.c_void_p),
                ("componentEnvironment", ctypes.c_void_p)]


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", [None, b"", b"  \t"])
def test_an_instance_needs_a_name(fmu_path, version, name, tmp_path):
    from fmpy import read_model_description
    lib = _lib(fmu_path, version, tmp_path)
    guid = read_model_description(str(fmu_path(RCR, version))).guid.encode()
    messages = []
    if version == "2.0":
        log = FMI2_LOGGER(lambda env, inst, status, cat, msg: messages.append(msg.decode()))
        cb = _Fmi2Callbacks(log, None, None, None, None)
        f = lib.fmi2Instantiate
        f.restype = ctypes.c_void_p
        f.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                      ctypes.POINTER(_Fmi2Callbacks), ctypes.c_int, ctypes.c_int]
        assert f(name, 1, guid, b"", ctypes.byref(cb), 0, 0) is None
        assert f(b"rcr", 1, guid, b"", ctypes.byref(cb), 0, 0) is not None   # with a name: made
    else:
        log = FMI3_LOGGER(lambda env, status, cat, msg: messages.append(msg.decode()))
        f = lib.fmi3InstantiateCoSimulation
        f.restype = ctypes.c_void_p
        f.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_int,
                      ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t,
                      ctypes.c_void_p, FMI3_LOGGER, ctypes.c_void_p]
        assert f(name, guid, b"", 0, 0, 0, 0, None, 0, None, log, None) is None
        assert f(b"rcr", guid, b"", 0, 0, 0, 0, None, 0, None, log, None) is not None
    want = "NULL" if name is None else "blank"
    assert len(messages) == 1 and f"instanceName is {want}" in messages[0], messages


def _reseal(blob: bytearray) -> bytes:
    blob[-4:] = struct.pack("<I", zlib.crc32(bytes(blob[:-4])))
    return bytes(blob)


@pytest.mark.parametrize("version", VERSIONS)
def test_a_serialized_state_that_does_not_fit_says_why(fmu_path, version):
    with FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6}) as fmu:
        fmu.step(1e-3)
        state = fmu.get_state()
        blob = bytearray(fmu.serialize(state))
        fmu.free_state(state)
        n = len(blob)
        nv = struct.unpack_from("<I", blob, 56)[0]
        with pytest.raises(FMUError, match=f"the buffer has {n - 8} bytes; a serialized state "
                                           f"of this model has {n}"):
            fmu.deserialize(bytes(blob[:-8]), 0.0)
        bad = bytearray(blob)
        struct.pack_into("<I", bad, 12, n + 8)
        with pytest.raises(FMUError, match=f"header gives its size as {n + 8} bytes, not the "
                                           f"{n} of this model"):
            fmu.deserialize(_reseal(bad), 0.0)
        bad = bytearray(blob)
        struct.pack_into("<I", bad, 56, nv + 1)
        with pytest.raises(FMUError, match=f"the state holds {nv + 1} variables, this model "
                                           f"has {nv}"):
            fmu.deserialize(_reseal(bad), 0.0)
