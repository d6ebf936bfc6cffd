"""Clocks that compiled code reads: the wall clock and this thread's CPU clock, in ns.

``clock_gettime(2)`` is called by its C name from inside a kernel (the symbol is resolved when
the kernel is loaded, so a cached kernel does not hold a stale function address).
Measured here (KVM guest, 2 cores): ``CLOCK_MONOTONIC`` about 40 ns a call (the vDSO, no
system call), ``CLOCK_THREAD_CPUTIME_ID`` about 1.1 us (a system call): the stepper reads the
wall clock at every step and the CPU clock nowhere on its hot path.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from cosim.core.jit import njit

CLOCK_MONOTONIC = 1
CLOCK_THREAD_CPUTIME_ID = 3


@intrinsic
def _clock_ns(typingctx, clock):
    """int64 nanoseconds of the clock ``clock`` (a Linux clock id), -1 if it cannot be read."""
    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        i32 = ir.IntType(32)
        spec_t = ir.LiteralStructType([i64, i64])
        fnty = ir.FunctionType(i32, [i32, spec_t.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        spec = cgutils.alloca_once(builder, spec_t)
        rc = builder.call(fn, [builder.trunc(args[0], i32), spec])
        sec = builder.load(builder.gep(spec, [i32(0), i32(0)]))
        nsec = builder.load(builder.gep(spec, [i32(0), i32(1)]))
        ns = builder.add(builder.mul(sec, i64(1_000_000_000)), nsec)
        return builder.select(builder.icmp_signed("==", rc, i32(0)), ns, i64(-1))
    return types.int64(types.int64), codegen


@njit(cache=True, inline="always")
def wall_ns():
    """The monotonic wall clock [ns] (CLOCK_MONOTONIC)."""
    return _clock_ns(CLOCK_MONOTONIC)


@njit(cache=True, inline="always")
def thread_cpu_ns():
    """The CPU time this thread has used [ns] (CLOCK_THREAD_CPUTIME_ID)."""
    return _clock_ns(CLOCK_THREAD_CPUTIME_ID)
