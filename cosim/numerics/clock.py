"""Clocks that compiled code reads: the wall clock and this thread's CPU clock, in ns.

``clock_gettime(2)`` is called by its C name from inside a kernel (the symbol is resolved when
the kernel is loaded, so a cached kernel does not hold a stale function address).
Measured here (KVM guest, 2 cores): ``CLOCK_MONOTONIC`` about 40 ns a call (the vDSO, no
system call), ``CLOCK_THREAD_CPUTIME_ID`` about 1.1 us (a system call): the stepper reads the
wall clock at every step and the CPU clock nowhere on its hot path.
"""

from __future__ import annotations

import sys

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from cosim.core.jit import njit

#: the clock ids of <time.h>, which differ between systems; None where ``clock_gettime`` is
#: missing (Windows) or its ``struct timespec`` is not two 64-bit integers (32-bit builds)
if sys.maxsize <= 2**32:
    CLOCK_MONOTONIC = CLOCK_THREAD_CPUTIME_ID = None
elif sys.platform.startswith("linux"):
    CLOCK_MONOTONIC, CLOCK_THREAD_CPUTIME_ID = 1, 3
elif sys.platform == "darwin":
    CLOCK_MONOTONIC, CLOCK_THREAD_CPUTIME_ID = 6, 16
else:
    CLOCK_MONOTONIC = CLOCK_THREAD_CPUTIME_ID = None
#: whether compiled code can read the clocks; without them the thread governor cannot
#: measure, and a run steps on one thread (:func:`cosim.numerics.governor.new_state`)
AVAILABLE = CLOCK_MONOTONIC is not None


@intrinsic
def _clock_ns(typingctx, clock):
    """int64 nanoseconds of the clock ``clock`` (a <time.h> clock id), -1 if it cannot be
    read."""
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


if AVAILABLE:
    @njit(cache=True, inline="always")
    def wall_ns():
        """The monotonic wall clock [ns] (CLOCK_MONOTONIC)."""
        return _clock_ns(CLOCK_MONOTONIC)

    @njit(cache=True, inline="always")
    def thread_cpu_ns():
        """The CPU time this thread has used [ns] (CLOCK_THREAD_CPUTIME_ID)."""
        return _clock_ns(CLOCK_THREAD_CPUTIME_ID)
else:       # no symbol to resolve: a kernel that named a missing one would crash at load
    @njit(cache=True, inline="always")
    def wall_ns():
        """No clock on this system: -1."""
        return -1

    @njit(cache=True, inline="always")
    def thread_cpu_ns():
        """No clock on this system: -1."""
        return -1
