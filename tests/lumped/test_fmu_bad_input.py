"""Bad input: parameters outside their physical range set through FMI give an error status
with a log message naming the parameter; wrong value references and calls in the wrong
state give an error, never a crash of the host process."""
from __future__ import annotations

import pytest

from cosim.fmi.instance import FMUError, FMUInstance

VERSIONS = ("2.0", "3.0")
LIVER = "Cosim.Organs.Liver"
RCR = "Cosim.Terminals.RCR"


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model,name,value", [
    (RCR, "R_p", -1.0e7), (RCR, "R_d", -5.0), (RCR, "C", -1e-9),
    (LIVER, "R_ha", -1.0), (LIVER, "R_pv", -2e7), (LIVER, "R_l", -1.0), (LIVER, "C_l", -1e-9),
    (LIVER, "M_2", -0.1),
])
def test_negative_parameter_is_rejected_naming_it(fmu_path, model, name, value, version):
    with pytest.raises(FMUError) as err:
        FMUInstance(fmu_path(model, version), parameters={name: value})
    msg = " ".join(err.value.messages)
    assert f"parameter {name} = " in msg and "below its minimum 0" in msg


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model,name", [(RCR, "R_d"), (RCR, "C"), (LIVER, "R_ha"), (LIVER, "C_l"),
                                        (LIVER, "M")])
def test_zero_where_division_is_rejected_at_initialization(fmu_path, model, name, version):
    params = {name: 0.0}
    if name == "M":
        params.update(M_1=0.0, M_2=0.0, M_3=0.0)
    with pytest.raises(FMUError, match="exitInitializationMode") as err:
        FMUInstance(fmu_path(model, version), parameters=params)
    assert any(m.startswith(f"invalid parameters: {name} must be positive")
               for m in err.value.messages)


@pytest.mark.parametrize("version", VERSIONS)
def test_lobe_masses_not_summing_to_M_is_an_error(fmu_path, version):
    with pytest.raises(FMUError) as err:
        FMUInstance(fmu_path(LIVER, version), parameters={"M": 1.5, "M_1": 1.0, "M_2": 0.45,
                                                           "M_3": 0.15})
    assert any("M_1 + M_2 + M_3 must equal M" in m for m in err.value.messages)


@pytest.mark.parametrize("version", VERSIONS)
def test_rejected_value_leaves_the_instance_usable(fmu_path, version):
    with FMUInstance(fmu_path(RCR, version), inputs={"Q_in": 1e-6}) as fmu:
        with pytest.raises(FMUError, match="variability fixed"):
            fmu.set({"R_p": 1.0})  # after initialization
        with pytest.raises(FMUError, match="not finite"):
            fmu.set({"Q_in": float("nan")})
        with pytest.raises(FMUError, match="calculated and cannot be set"):
            fmu.set({"P_in": 1.0})
        fmu.step(1e-3)
        assert fmu.get("P_in")[0] > 0


@pytest.mark.parametrize("version", VERSIONS)
def test_wrong_value_reference_is_an_error(fmu_path, version):
    with FMUInstance(fmu_path(RCR, version)) as fmu:
        n = len(fmu.vr) + 10
        with pytest.raises(FMUError, match="unknown value reference"):
            fmu._call("getReal" if version == "2.0" else "getFloat64", [n])
        with pytest.raises(FMUError, match="unknown value reference"):
            fmu._call("setReal" if version == "2.0" else "setFloat64", [n], [1.0])
        with pytest.raises(FMUError, match="not an output, state or derivative"):
            fmu._call("getDirectionalDerivative", [fmu.vr["R_p"]], [fmu.vr["Q_in"]], [1.0])
        fmu.step(1e-3)  # still alive


@pytest.mark.parametrize("version", VERSIONS)
def test_calls_in_the_wrong_state_are_errors(fmu_path, version, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException

    path = fmu_path(RCR, version)
    md = read_model_description(str(path))
    unzip = extract(str(path), unzipdir=str(tmp_path / "fmu"))
    messages = []
    if version == "2.0":
        from fmpy.fmi2 import FMU2Slave

        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                        modelIdentifier=md.coSimulation.modelIdentifier)
        fmu.instantiate()
        with pytest.raises(FMICallException):
            fmu.doStep(0.0, 1e-3)  # before initialization
        with pytest.raises(FMICallException):
            fmu.exitInitializationMode()  # not in initialization mode
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        with pytest.raises(FMICallException):
            fmu.enterInitializationMode()  # twice
        fmu.exitInitializationMode()
        with pytest.raises(FMICallException):
            fmu.doStep(0.0, -1.0)  # negative step
        fmu.terminate()
        with pytest.raises(FMICallException):
            fmu.doStep(0.0, 1e-3)  # after terminate
        fmu.freeInstance()
    else:
        from fmpy.fmi3 import FMU3Slave

        fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzip,
                        modelIdentifier=md.coSimulation.modelIdentifier)
        fmu.instantiate(logMessage=lambda env, status, cat, msg: messages.append(msg))
        with pytest.raises(FMICallException):
            fmu.doStep(0.0, 1e-3)
        with pytest.raises(FMICallException):
            fmu.exitInitializationMode()
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        with pytest.raises(FMICallException):
            fmu.updateDiscreteStates()  # not in event mode
        fmu.terminate()
        with pytest.raises(FMICallException):
            fmu.doStep(0.0, 1e-3)
        fmu.freeInstance()
        assert any(b"must not be called in" in m for m in messages)


@pytest.mark.parametrize("version", VERSIONS)
def test_wrong_guid_is_refused(fmu_path, version, tmp_path):
    from fmpy import extract, read_model_description

    path = fmu_path(RCR, version)
    md = read_model_description(str(path))
    unzip = extract(str(path), unzipdir=str(tmp_path / "fmu"))
    if version == "2.0":
        from fmpy.fmi2 import FMU2Slave as Slave
    else:
        from fmpy.fmi3 import FMU3Slave as Slave
    fmu = Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=unzip,
                modelIdentifier=md.coSimulation.modelIdentifier)
    with pytest.raises(Exception, match="instantiate"):
        if version == "2.0":
            fmu.instantiate()
        else:
            fmu.instantiate(logMessage=lambda *a: None)
    fmu.freeLibrary()


@pytest.mark.parametrize("version", VERSIONS)
def test_null_or_foreign_instance_pointer_is_an_error(fmu_path, version, tmp_path):
    """Calls with a NULL or a non-instance pointer return an error status."""
    import ctypes

    from fmpy import extract

    unzip = extract(str(fmu_path(RCR, version)), unzipdir=str(tmp_path / "fmu"))
    platform = "linux64" if version == "2.0" else "x86_64-linux"
    lib = ctypes.CDLL(f"{unzip}/binaries/{platform}/Cosim_Terminals_RCR.so")
    prefix = "fmi2" if version == "2.0" else "fmi3"
    garbage = ctypes.create_string_buffer(4096)  # zeros: not an instance
    for ptr in (None, ctypes.cast(garbage, ctypes.c_void_p)):
        f = getattr(lib, f"{prefix}ExitInitializationMode")
        f.restype, f.argtypes = ctypes.c_int, [ctypes.c_void_p]
        assert f(ptr) == 3
        get = getattr(lib, f"{prefix}GetReal" if version == "2.0" else "fmi3GetFloat64")
        get.restype = ctypes.c_int
        vr, val = (ctypes.c_uint32 * 1)(1), (ctypes.c_double * 1)()
        args = (ptr, vr, ctypes.c_size_t(1), val) + (() if version == "2.0" else (ctypes.c_size_t(1),))
        assert get(*args) == 3
