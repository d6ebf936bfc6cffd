"""FMI C functions called from compiled code through their addresses.

:class:`cosim.fmi.instance.FMUInstance` loads an FMU's shared library (fmpy) and instantiates
it; the compiled master loop then calls the FMU's own ``fmi2SetReal``, ``fmi2DoStep``, ... (or
their FMI 3.0 equivalents) directly, through the function addresses of
:meth:`~cosim.fmi.instance.FMUInstance.function_addresses` (one per slot of
:mod:`cosim.fmi.functions`, which lists the functions of each slot). An address is an ``int64``
argument of the kernel, so the machine code does not depend on where a library was loaded and
stays cacheable. Each call here costs a few nanoseconds beyond the FMU's own work (a
Python-level fmpy call costs microseconds); the functions are inlined into their callers, so
that a call passes no array structures beyond the C call's own arguments.

Every pointer argument (instance, value-reference and value arrays, FMU-state handles) is passed
as an integer address; C ``bool`` arguments are passed as 32-bit integers (0 or 1), which the
x86-64 and AArch64 calling conventions read the same way. Every function returns the FMI status
(0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from cosim.core.jit import njit
from cosim.fmi.functions import FMI2, FN_DERIV, FN_GET, FN_GET_STATE, FN_SET, FN_SET_STATE, FN_STEP

_I32 = ir.IntType(32)
_I64 = ir.IntType(64)
_PTR = ir.IntType(8).as_pointer()
_DBL = ir.DoubleType()

# argument kinds of the C signatures: p pointer, n size_t, d double, b bool (as int32)
_LL = {"p": _PTR, "n": _I64, "d": _DBL, "b": _I32}


def _signature_and_codegen(kinds: str):
    argtys = [types.float64 if k == "d" else types.int64 for k in kinds]
    sig = types.int32(types.int64, *argtys)

    def codegen(context, builder, signature, llargs):
        fnty = ir.FunctionType(_I32, [_LL[k] for k in kinds])
        fn = builder.inttoptr(llargs[0], fnty.as_pointer())
        cargs = []
        for k, v in zip(kinds, llargs[1:]):
            if k == "p":
                cargs.append(builder.inttoptr(v, _PTR))
            elif k == "b":
                cargs.append(builder.trunc(v, _I32))
            else:
                cargs.append(v)
        return builder.call(fn, cargs)

    return sig, codegen


def _caller(kinds: str):
    """An intrinsic ``f(address, *args) -> int32`` that calls the C function at ``address``
    with the C signature ``int (kinds...)``; pointers and sizes are given as int64. (numba's
    intrinsics take a fixed number of arguments, hence one definition per arity.)"""
    n = len(kinds)
    if n == 2:
        @intrinsic
        def call(typingctx, addr, a, b):
            return _signature_and_codegen(kinds)
    elif n == 4:
        @intrinsic
        def call(typingctx, addr, a, b, c, d):
            return _signature_and_codegen(kinds)
    elif n == 5:
        @intrinsic
        def call(typingctx, addr, a, b, c, d, e):
            return _signature_and_codegen(kinds)
    elif n == 7:
        @intrinsic
        def call(typingctx, addr, a, b, c, d, e, f, g):
            return _signature_and_codegen(kinds)
    elif n == 8:
        @intrinsic
        def call(typingctx, addr, a, b, c, d, e, f, g, h):
            return _signature_and_codegen(kinds)
    elif n == 9:
        @intrinsic
        def call(typingctx, addr, a, b, c, d, e, f, g, h, i):
            return _signature_and_codegen(kinds)
    else:  # pragma: no cover - programming error
        raise ValueError(kinds)
    return call


_c_p_p_n_p = _caller("ppnp")              # fmi2SetReal / fmi2GetReal
_c_p_p_n_p_n = _caller("ppnpn")           # fmi3SetFloat64 / fmi3GetFloat64
_c_p_d_d_b = _caller("pddb")              # fmi2DoStep
_c_p_d_d_b_p_p_p_p = _caller("pddbpppp")  # fmi3DoStep
_c_p_p = _caller("pp")                    # get/set FMU state
_c_deriv2 = _caller("ppnpnpp")            # fmi2GetDirectionalDerivative
_c_deriv3 = _caller("ppnpnpnpn")          # fmi3GetDirectionalDerivative


@intrinsic
def _store_u32(typingctx, addr, value):
    """``*(uint32_t*)addr = value``: a value reference into the scratch array, without an
    array view (a view costs more than the FMI call it prepares)."""
    def codegen(context, builder, signature, llargs):
        ptr = builder.inttoptr(llargs[0], _I32.as_pointer())
        builder.store(builder.trunc(llargs[1], _I32), ptr)
        return context.get_dummy_value()
    return types.void(types.int64, types.int64), codegen


@intrinsic
def _load_u8(typingctx, addr):
    """``*(uint8_t*)addr`` (an FMI 3.0 Boolean written by the FMU)."""
    def codegen(context, builder, signature, llargs):
        ptr = builder.inttoptr(llargs[0], ir.IntType(8).as_pointer())
        return builder.zext(builder.load(ptr), _I64)
    return types.int64(types.int64), codegen


# byte offsets in a component's scratch array (float64[8])
_VALUE = 0        # the value set or read
_VR = 8           # its value reference (uint32)
_FLAGS = 16       # fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn (bool)
_LAST_TIME = 32   # fmi3DoStep: lastSuccessfulTime
_DVR_OUT = 40     # directional derivative: value references of the unknown ...
_DVR_IN = 44      # ... and of the known (uint32)
_SEED = 48        # the seed, 1
_DERIV = 56       # the derivative


@njit(cache=True, inline="always")
def fmi_set(version, fn, inst, vr, value, scratch):
    """Set one real input (value reference ``vr``) to ``value``. ``scratch``: float64[8]
    work array (slots 0-1 hold the value and the reference)."""
    base = scratch.ctypes.data
    scratch[0] = value
    _store_u32(base + _VR, vr)
    if version == FMI2:
        return _c_p_p_n_p(fn[FN_SET], inst, base + _VR, 1, base + _VALUE)
    return _c_p_p_n_p_n(fn[FN_SET], inst, base + _VR, 1, base + _VALUE, 1)


@njit(cache=True, inline="always")
def fmi_get(version, fn, inst, vr, scratch):
    """Read one real variable; returns (status, value)."""
    base = scratch.ctypes.data
    _store_u32(base + _VR, vr)
    if version == FMI2:
        st = _c_p_p_n_p(fn[FN_GET], inst, base + _VR, 1, base + _VALUE)
    else:
        st = _c_p_p_n_p_n(fn[FN_GET], inst, base + _VR, 1, base + _VALUE, 1)
    return st, scratch[0]


@njit(cache=True, inline="always")
def _real_array_call(version, f, inst, vrs, values, lo, n):
    """``fmi2SetReal``/``fmi2GetReal`` (``f``; FMI 3.0: ``fmi3Set/GetFloat64``) on the value
    references ``vrs[lo:lo+n]`` (uint32) and the values ``values[lo:lo+n]`` (float64)."""
    if n == 0:
        return 0
    vr = vrs.ctypes.data + 4 * lo
    val = values.ctypes.data + 8 * lo
    if version == FMI2:
        return _c_p_p_n_p(f, inst, vr, n, val)
    return _c_p_p_n_p_n(f, inst, vr, n, val, n)


@njit(cache=True, inline="always")
def fmi_set_many(version, fn, inst, vrs, values, lo, n):
    """Set ``n`` real inputs in one call: value references ``vrs[lo:lo+n]`` (uint32 array) to
    ``values[lo:lo+n]`` (float64 array); FMI passes arrays (``fmi2SetReal(c, vr, nvr,
    value)``), so a component's inputs cost one call, not one each. Returns the status."""
    return _real_array_call(version, fn[FN_SET], inst, vrs, values, lo, n)


@njit(cache=True, inline="always")
def fmi_get_many(version, fn, inst, vrs, values, lo, n):
    """Read ``n`` real variables in one call: value references ``vrs[lo:lo+n]`` (uint32) into
    ``values[lo:lo+n]``. Returns the status."""
    return _real_array_call(version, fn[FN_GET], inst, vrs, values, lo, n)


@njit(cache=True, inline="always")
def fmi_step(version, fn, inst, t, h, scratch):
    """One communication step from ``t`` [s] of size ``h`` [s]; returns the status. An FMI 3.0
    step that returns early (``earlyReturn``) or asks to terminate counts as Discard."""
    if version == FMI2:
        return _c_p_d_d_b(fn[FN_STEP], inst, t, h, 0)
    base = scratch.ctypes.data
    _store_u32(base + _FLAGS, 0)
    st = _c_p_d_d_b_p_p_p_p(fn[FN_STEP], inst, t, h, 0, base + _FLAGS, base + _FLAGS + 1,
                            base + _FLAGS + 2, base + _LAST_TIME)
    if st == 0 and (_load_u8(base + _FLAGS + 1) != 0 or _load_u8(base + _FLAGS + 2) != 0):
        return 2
    return st


@njit(cache=True, inline="always")
def fmi_get_state(version, fn, inst, handle_cell):
    """Save the FMU state into the handle stored in ``handle_cell`` (int64[1]; 0 allocates a
    new state, which the FMU then reuses on the next call)."""
    return _c_p_p(fn[FN_GET_STATE], inst, handle_cell.ctypes.data)


@njit(cache=True, inline="always")
def fmi_set_state(version, fn, inst, handle):
    """Restore the FMU state saved in ``handle``."""
    return _c_p_p(fn[FN_SET_STATE], inst, handle)


@njit(cache=True, inline="always")
def fmi_derivative(version, fn, inst, vr_out, vr_in, scratch):
    """d(out)/d(in) by the FMU's directional derivative; returns (status, value)."""
    base = scratch.ctypes.data
    _store_u32(base + _DVR_OUT, vr_out)
    _store_u32(base + _DVR_IN, vr_in)
    scratch[6] = 1.0
    if version == FMI2:
        st = _c_deriv2(fn[FN_DERIV], inst, base + _DVR_OUT, 1, base + _DVR_IN, 1, base + _SEED,
                       base + _DERIV)
    else:
        st = _c_deriv3(fn[FN_DERIV], inst, base + _DVR_OUT, 1, base + _DVR_IN, 1, base + _SEED,
                       1, base + _DERIV, 1)
    return st, scratch[7]
