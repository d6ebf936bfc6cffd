"""One co-simulation instance of an FMU (FMI 2.0 or 3.0), addressed by variable names.

:class:`FMUInstance` is cosim's one Python interface to a running FMU, a thin layer over fmpy
(whose calls map 1:1 to the FMI functions): instantiate, initialize with parameters and inputs,
set and get values by name, step, reset, get/set/serialize FMU states, directional
derivatives. The FMU's log messages are collected in :attr:`FMUInstance.messages`, and a failed
FMI call raises :class:`FMUError` carrying those messages. The FMU is extracted once into a
private temporary folder that :meth:`FMUInstance.close` removes.

Each of those calls goes through fmpy's Python layer (several microseconds). Two faster ways
reach the FMU's own C functions:

* :meth:`FMUInstance.stepper`: a :class:`Stepper` that sets inputs, steps and gets outputs
  through preallocated ctypes buffers (about 1-2 us per step, for Python loops such as the
  liver circuit of :mod:`cosim.clinical.liver`);
* :meth:`FMUInstance.function_addresses` and :attr:`FMUInstance.address`: the C functions'
  addresses (slots of :mod:`cosim.fmi.functions`) and the instance pointer, which the compiled
  master loop calls through :mod:`cosim.numerics.fmi_calls` (nanoseconds beyond the FMU's work).
"""
from __future__ import annotations

import ctypes
import os
import shutil
from ctypes import byref
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from cosim.core.errors import CosimError
from cosim.fmi import archive
from cosim.fmi.functions import C_NAMES, FN_SLOTS, version_code


# fmpy's native logger proxy (which formats FMI 2 variadic messages) keeps one Python logger
# for the whole process, so there is one module-level logger that is never freed; it
# dispatches on the component environment to the instance's message list, and prints
# messages of other FMUs like fmpy's default logger does.
_FMI2_SINKS: dict[int, list[str]] = {}
_FMI2_LOGGER = None
_next_key = [1]


def _fmi2_log(env, instance_name, status, category, message) -> None:
    text = message.decode("utf-8", "replace") if message else ""
    sink = _FMI2_SINKS.get(env or 0)
    if sink is not None:
        sink.append(text)
    else:
        label = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"][status] \
            if 0 <= status < 6 else str(status)
        print(f"[{label}] {text}")


def _register_fmi2_sink(messages: list[str]) -> int:
    key = _next_key[0]
    _next_key[0] += 1
    _FMI2_SINKS[key] = messages
    return key


def _fmi2_callbacks(key: int):
    global _FMI2_LOGGER
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    if _FMI2_LOGGER is None:
        _FMI2_LOGGER = fmi2CallbackLoggerTYPE(_fmi2_log)
    cb = fmi2CallbackFunctions()
    cb.logger = _FMI2_LOGGER
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = key
    addLoggerProxy(byref(cb))
    return cb


class FMUError(CosimError, RuntimeError):
    """An FMI call returned an error status; ``messages`` holds the FMU's log messages."""

    def __init__(self, call: str, messages: list[str]):
        super().__init__(f"{call} failed: " + ("; ".join(messages) or "no message from the FMU"))
        self.messages = messages


class FMUInstance:
    """One initialized co-simulation instance.

    Args:
        path: the ``.fmu`` file.
        parameters: parameter values set before initialization (SI units, by name).
        inputs: input values set during initialization (by name).
        start_time: the start time [s].
        logging: ask the FMU for all log messages (errors are always reported).
        validate: check the model description with fmpy's validator (off for FMUs of other
            tools whose descriptions have harmless defects, once cosim has checked them).
    """

    def __init__(self, path: str | Path, parameters: Mapping[str, float] | None = None,
                 inputs: Mapping[str, float] | None = None, start_time: float = 0.0,
                 logging: bool = False, instance_name: str = "cosim", validate: bool = True):
        self.path = Path(path)
        self.md = read_model_description(str(self.path), validate=validate)
        self.fmi_version = self.md.fmiVersion
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.messages: list[str] = []
        self._tmp = self._dir = str(archive.extract(self.path, prefix="cosim-fmu-run-"))
        self._fmu = None
        self._anchor(float(start_time))
        self._logging = logging
        self._name = instance_name
        try:
            self._instantiate()
            self.initialize(parameters or {}, inputs or {}, start_time)
        except BaseException:
            self.close()
            raise

    # -- construction ------------------------------------------------------------------
    def _instantiate(self) -> None:
        cwd = os.getcwd()
        try:
            self._load_and_instantiate()
        except FMUError:
            raise
        except Exception as err:   # fmpy raises a plain Exception when the binary does not load
            os.chdir(cwd)          # (and leaves the process in the binary's folder)
            text = str(err).replace(str(self._dir) + "/", "")
            raise FMUError("loading the FMU's binary", [
                f"{text} (the FMU's binary for this platform is not a shared library this "
                "machine can load)"]) from None

    def _load_and_instantiate(self) -> None:
        ident = self.md.coSimulation.modelIdentifier
        if self.fmi_version == "2.0":
            from fmpy.fmi2 import FMU2Slave

            self._sink_key = _register_fmi2_sink(self.messages)
            cb = _fmi2_callbacks(self._sink_key)
            self._callbacks = (cb,)  # keep alive
            self._fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self._dir,
                                  modelIdentifier=ident, instanceName=self._name)
            self._fmu.instantiate(callbacks=cb, loggingOn=self._logging)
        else:
            from fmpy.fmi3 import FMU3Slave

            def log_message(env, status, category, message):
                self.messages.append(message.decode("utf-8", "replace"))

            self._callbacks = (log_message,)
            self._fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self._dir,
                                  modelIdentifier=ident, instanceName=self._name)
            self._fmu.instantiate(loggingOn=self._logging, logMessage=log_message)

    def _call(self, name: str, *args):
        self._alive(name)
        n = len(self.messages)
        try:
            return getattr(self._fmu, name)(*args)
        except FMICallException as e:
            raise FMUError(name, self.messages[n:] or [str(e)]) from e

    def _alive(self, call: str) -> None:
        """Refuse a call on a closed instance (its C memory is freed)."""
        if self._fmu is None:
            raise FMUError(call, [f"the instance of {self.md.modelName} is closed"])

    def _vrs(self, names: Iterable[str]) -> list[int]:
        try:
            return [self.vr[n] for n in names]
        except KeyError as e:
            raise KeyError(f"{self.md.modelName} has no variable {e.args[0]}") from None

    def initialize(self, parameters: Mapping[str, float], inputs: Mapping[str, float],
                   start_time: float) -> None:
        """Set parameters, enter and exit initialization mode with the given inputs."""
        if self.fmi_version == "2.0":
            self._call("setupExperiment", None, start_time)
            self.set(parameters)
            self._call("enterInitializationMode")
        else:
            self.set(parameters)
            self._call("enterInitializationMode", None, start_time)
        self.set(inputs)
        self._call("exitInitializationMode")
        self._anchor(float(start_time))

    def _anchor(self, t: float) -> None:
        # time is t_anchor + n*h while the step size h stays the same (no accumulated sums)
        self.time, self._t_anchor, self._n, self._h = t, t, 0, None

    def reset(self, parameters: Mapping[str, float] | None = None,
              inputs: Mapping[str, float] | None = None, start_time: float = 0.0) -> None:
        """Reset the instance and initialize it again (reuse it between runs)."""
        self._call("reset")
        self.initialize(parameters or {}, inputs or {}, start_time)

    # -- values ------------------------------------------------------------------------
    def set(self, values: Mapping[str, float]) -> None:
        """Set parameters (before the end of initialization) or inputs, by name, SI units."""
        if not values:
            return
        real = {n: v for n, v in values.items() if self._setter(n) is None}
        if real:
            vrs = self._vrs(real)
            vals = [float(v) for v in real.values()]
            self._call("setReal" if self.fmi_version == "2.0" else "setFloat64", vrs, vals)
        for n, v in values.items():     # Integer, Boolean, Enumeration, String: one by one
            setter = self._setter(n)
            if setter is not None:
                self._call(setter, self._vrs([n]), [v])

    def _setter(self, name: str) -> str | None:
        """fmpy's setter of a non-real variable (None for Real/Float64 or unknown names)."""
        v = self.variables.get(name)
        kind = None if v is None else v.type
        if kind in (None, "Real", "Float64"):
            return None
        if kind == "Enumeration":
            return "setInteger" if self.fmi_version == "2.0" else "setInt64"
        return "set" + kind

    def get(self, *names: str) -> np.ndarray:
        """Current values of the named variables (outputs reflect the inputs last set)."""
        vrs = self._vrs(names)
        return np.array(self._call("getReal" if self.fmi_version == "2.0" else "getFloat64", vrs))

    def get_dict(self, names: Iterable[str]) -> dict[str, float]:
        """``{name: value}`` for the named variables."""
        names = list(names)
        return dict(zip(names, self.get(*names)))

    def step(self, h: float) -> None:
        """One communication step of size ``h`` [s] from the current time."""
        self._call("doStep", self.time, h)
        if h != self._h:
            self._t_anchor, self._n, self._h = self.time, 0, h
        self._n += 1
        self.time = self._t_anchor + self._n * h

    def directional(self, unknowns: list[str], knowns: list[str], seed: list[float]) -> np.ndarray:
        """Directional derivative d(unknowns) = J d(knowns), J = d unknowns / d knowns."""
        return np.array(self._call("getDirectionalDerivative", self._vrs(unknowns),
                                   self._vrs(knowns), list(seed)))

    # -- FMU state ---------------------------------------------------------------------
    def get_state(self):
        """A copy of the FMU state, as ``(handle, time)``; free it with :meth:`free_state`."""
        return (self._call("getFMUstate" if self.fmi_version == "2.0" else "getFMUState"), self.time)

    def set_state(self, state) -> None:
        """Restore a state from :meth:`get_state` or :meth:`deserialize`."""
        handle, t = state
        self._call("setFMUstate" if self.fmi_version == "2.0" else "setFMUState", handle)
        self._anchor(t)

    def free_state(self, state) -> None:
        """Release a state from :meth:`get_state` or :meth:`deserialize`."""
        self._call("freeFMUstate" if self.fmi_version == "2.0" else "freeFMUState", state[0])

    def serialize(self, state) -> bytes:
        """The bytes of a state (restorable in another instance of the same FMU)."""
        return bytes(self._call("serializeFMUstate" if self.fmi_version == "2.0"
                                else "serializeFMUState", state[0]))

    def deserialize(self, data: bytes, time: float):
        """A state from :meth:`serialize`'s bytes, at ``time``."""
        name = "deSerializeFMUstate" if self.fmi_version == "2.0" else "deserializeFMUState"
        return (self._call(name, data), time)

    # -- the FMU's own C functions -----------------------------------------------------
    @property
    def version(self) -> int:
        """The version code (:data:`cosim.fmi.functions.FMI2` or ``FMI3``)."""
        return version_code(self.fmi_version)

    @property
    def address(self) -> int:
        """The instance pointer (``fmi2Component`` / ``fmi3Instance``) as an integer."""
        self._alive("address")
        handle = self._fmu.component
        return int(handle.value if hasattr(handle, "value") else handle)

    def function_addresses(self) -> np.ndarray:
        """The addresses of the C functions of the slots of :mod:`cosim.fmi.functions`
        (``int64[FN_SLOTS]``; 0 for a function the binary does not export)."""
        fn = np.zeros(FN_SLOTS, dtype=np.int64)
        for k, name in enumerate(C_NAMES[self.version]):
            f = getattr(self._fmu.dll, name, None)
            if f is not None:
                fn[k] = ctypes.cast(f, ctypes.c_void_p).value
        return fn

    def stepper(self, inputs: Sequence[str], outputs: Sequence[str]) -> "Stepper":
        """A :class:`Stepper` of this instance for the real ``inputs`` and ``outputs``."""
        return Stepper(self, inputs, outputs)

    # -- end ---------------------------------------------------------------------------
    def close(self) -> None:
        """Terminate and free the instance and remove its extracted files."""
        if self._fmu is not None:
            try:
                self._fmu.terminate()
            except FMICallException:
                pass
            self._fmu.freeInstance()
            self._fmu = None
        _FMI2_SINKS.pop(getattr(self, "_sink_key", None), None)
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self) -> "FMUInstance":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def raw(self):
        """The underlying fmpy object (for calls this layer does not wrap)."""
        return self._fmu


class Stepper:
    """Set real inputs, do one step, get real outputs through the FMU's C functions
    (``fmi2SetReal``, ``fmi2DoStep``, ``fmi2GetReal`` or their FMI 3.0 equivalents) with
    preallocated ctypes buffers: about 1-2 us per step where fmpy's wrappers take ~20 us.

    Any status other than OK (and an FMI 3.0 step that returns early or asks to terminate)
    raises :class:`FMUError` with the FMU's last messages. The step's start time is the
    caller's (``t``): a stepper does not move :attr:`FMUInstance.time`.
    """

    def __init__(self, instance: FMUInstance, inputs: Sequence[str], outputs: Sequence[str]):
        self.instance = instance
        self._c = ctypes.c_void_p(instance.address)
        fmi3 = instance.fmi_version != "2.0"
        self._fmi3 = fmi3
        fn = instance.function_addresses()
        names = C_NAMES[instance.version]
        for k in range(3):
            if fn[k] == 0:
                raise FMUError(names[k], [f"the binary does not export {names[k]}"])
        vp, u32p, dp, sz = ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint32), \
            ctypes.POINTER(ctypes.c_double), ctypes.c_size_t
        if fmi3:
            bp = ctypes.POINTER(ctypes.c_bool)
            rw = ctypes.CFUNCTYPE(ctypes.c_int, vp, u32p, sz, dp, sz)
            do = ctypes.CFUNCTYPE(ctypes.c_int, vp, ctypes.c_double, ctypes.c_double,
                                  ctypes.c_bool, bp, bp, bp, dp)
        else:
            rw = ctypes.CFUNCTYPE(ctypes.c_int, vp, u32p, sz, dp)
            do = ctypes.CFUNCTYPE(ctypes.c_int, vp, ctypes.c_double, ctypes.c_double,
                                  ctypes.c_int)
        self._set, self._get = rw(int(fn[0])), rw(int(fn[1]))
        self._do = do(int(fn[2]))
        self._names = names
        self.n_in, self.n_out = len(inputs), len(outputs)
        self._vr_in = (ctypes.c_uint32 * max(1, self.n_in))(*instance._vrs(inputs))
        self._val_in = (ctypes.c_double * max(1, self.n_in))()
        self._vr_out = (ctypes.c_uint32 * max(1, self.n_out))(*instance._vrs(outputs))
        self._val_out = (ctypes.c_double * max(1, self.n_out))()
        self._out = np.frombuffer(self._val_out, dtype=np.float64)[:self.n_out]
        if fmi3:
            # eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime
            self._flags = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool())
            self._last = ctypes.c_double()
            self._fargs = tuple(ctypes.byref(f) for f in self._flags) + (ctypes.byref(self._last),)

    def _fail(self, call: str):
        return FMUError(call, self.instance.messages[-3:])

    def outputs(self) -> np.ndarray:
        """The outputs' current values (a new array)."""
        self.instance._alive(self._names[1])
        if self._fmi3:
            st = self._get(self._c, self._vr_out, self.n_out, self._val_out, self.n_out)
        else:
            st = self._get(self._c, self._vr_out, self.n_out, self._val_out)
        if st != 0:
            raise self._fail(self._names[1])
        return self._out.copy()

    def set_inputs(self, values: Sequence[float]) -> None:
        """Set the inputs (in the order given to the stepper)."""
        self.instance._alive(self._names[0])
        for k in range(self.n_in):
            self._val_in[k] = values[k]
        if self._fmi3:
            st = self._set(self._c, self._vr_in, self.n_in, self._val_in, self.n_in)
        else:
            st = self._set(self._c, self._vr_in, self.n_in, self._val_in)
        if st != 0:
            raise self._fail(self._names[0])

    def do_step(self, t: float, h: float) -> None:
        """One communication step of size ``h`` [s] from ``t`` [s]."""
        self.instance._alive(self._names[2])
        if self._fmi3:
            st = self._do(self._c, t, h, True, *self._fargs)
            if st == 0 and (self._flags[1].value or self._flags[2].value):
                raise FMUError(self._names[2], self.instance.messages[-3:] or [
                    "the FMU ended the step early or asked to terminate"])
        else:
            st = self._do(self._c, t, h, 1)
        if st != 0:
            raise self._fail(self._names[2])

    def __call__(self, values: Sequence[float], t: float, h: float) -> np.ndarray:
        """Set the inputs to ``values``, step from ``t`` by ``h``, return the outputs."""
        self.set_inputs(values)
        self.do_step(t, h)
        return self.outputs()
