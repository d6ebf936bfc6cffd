"""Loading compiled kernels from numba's cache without numba's compiler set-up.

numba refreshes its target context before every load from the cache, and the first refresh
imports and installs every lowering and typing registry of its compiler (numpy's array maths,
strings, random numbers, polynomials...; ``numba.np.arraymath`` imports ``scipy.linalg`` to
probe BLAS): 0.2-0.4 s of CPU, a quarter of a small ``cosim run``'s process. Rebuilding a
cached kernel needs none of it: its machine code is in the cache, its callees' code linked in,
and the arguments of a call are typed by ``typeof``, which uses no registry. What it does need
is numba's runtime (NRT), set up here as the refresh would. A real compilation (a kernel not in
the cache, or a new signature) still gets the whole set-up: numba's compiler refreshes both
contexts itself before it types a function. :func:`install` is called by
:mod:`cosim.core.jit`. It relies on numba's internals, so it is installed only for the numba
releases it was checked on (``TESTED``); with any other release, or if those internals are not
there, numba's own load path stays (slower, still right).
"""

from __future__ import annotations

#: numba's own ``Cache.load_overload`` (with the refresh) once :func:`install` replaced it;
#: ``tests/app/test_startup_kernels.py`` compares the two load paths bit for bit.
numba_load_overload = None

#: numba releases (major, minor) whose cache internals this module was checked against
TESTED = {(0, 68)}


def _load_without_compiler_setup(self, sig, target_context):
    """``Cache.load_overload`` of numba without ``target_context.refresh()``: NRT set up, then
    the cached overload rebuilt (None if the cache has no entry for ``sig``)."""
    from numba.core.runtime import rtsys     # (numba is imported: jit.py called install())
    rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)


def install() -> bool:
    """Make numba load cached kernels without its compiler set-up; True if it does."""
    global numba_load_overload
    if numba_load_overload is not None:
        return True
    try:
        import numba
        from numba.core.caching import Cache
        from numba.core.runtime import rtsys
    except ImportError:
        return False
    if tuple(int(x) for x in numba.__version__.split(".")[:2]) not in TESTED:
        return False
    if not (hasattr(rtsys, "initialize") and all(
            hasattr(Cache, a) for a in ("load_overload", "_load_overload",
                                        "_guard_against_spurious_io_errors"))):
        return False
    numba_load_overload = Cache.load_overload
    Cache.load_overload = _load_without_compiler_setup
    return True
