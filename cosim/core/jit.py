"""The compiler of the hot loop: numba's ``njit``, with a cache that cannot go stale.

numba caches compiled functions next to their source, keyed by that one file; a kernel that
inlines or calls functions of other files keeps its old machine code when only those files
change. cosim's kernels therefore share one cache folder named by a hash of all kernel sources
(``cosim/physics``, ``cosim/numerics`` and this file): any edit starts a fresh cache. The folder is
``$NUMBA_CACHE_DIR/<hash>`` if that variable is set, else ``$XDG_CACHE_HOME/cosim/numba/<hash>``
(``~/.cache/...``).
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import numba

from cosim.core import kernel_cache

_PKG = Path(__file__).resolve().parent.parent        # cosim/
_SOURCES = ([_PKG / "core" / "jit.py"] + sorted((_PKG / "physics").glob("*.py"))
            + sorted((_PKG / "numerics").glob("*.py")))
SOURCE_HASH = hashlib.sha256(b"".join(p.read_bytes() for p in _SOURCES)).hexdigest()[:16]

_base = os.environ.get("NUMBA_CACHE_DIR") or str(
    Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cosim" / "numba")
numba.config.CACHE_DIR = str(Path(_base) / SOURCE_HASH)

#: The kernels' decorator: numba's ``njit`` without its reference counting (NRT). The kernels
#: allocate nothing; they work on arrays the Python side owns for the whole call. With NRT every
#: array view and every array passed to a non-inlined kernel costs an atomic increment and
#: decrement, which ``perf`` showed to be about 2/3 of the per-step time of a 10-cell vessel.
#: A kernel that tries to allocate (``np.zeros``...) fails to compile under this flag.
#: ``error_model="numpy"``: a division by zero gives inf or NaN (IEEE) instead of a check and a
#: Python exception on every division, so that loops with divisions vectorise; kernels test
#: their results for finiteness and report a numerical failure with its place.
njit = functools.partial(numba.njit, _nrt=False, error_model="numpy")
prange = numba.prange

#: OpenMP (GNU libgomp, which comes with gcc) starts a parallel region in a few microseconds;
#: TBB took 150-600 us here, numba's own workqueue about 95 us.
numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]


# a cached kernel is loaded without numba's compiler set-up (cosim/core/kernel_cache.py: that
# module is not hashed above, as it changes no compiled code)
kernel_cache.install()
