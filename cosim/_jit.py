"""The compiler of the hot loop: numba's ``njit``, with a cache that cannot go stale.

numba caches compiled functions next to their source, keyed by that one file; a kernel that
inlines or calls functions of other files keeps its old machine code when only those files
change. cosim's kernels therefore share one cache folder named by a hash of all kernel sources
(``cosim/physics``, ``cosim/numerics``): any edit starts a fresh cache. The folder is
``$NUMBA_CACHE_DIR/<hash>`` if that variable is set, else ``$XDG_CACHE_HOME/cosim/numba/<hash>``
(``~/.cache/...``).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_PKG = Path(__file__).resolve().parent
_SOURCES = sorted((_PKG / "physics").glob("*.py")) + sorted((_PKG / "numerics").glob("*.py"))
SOURCE_HASH = hashlib.sha256(b"".join(p.read_bytes() for p in _SOURCES)).hexdigest()[:16]

_base = os.environ.get("NUMBA_CACHE_DIR") or str(
    Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cosim" / "numba")
numba.config.CACHE_DIR = str(Path(_base) / SOURCE_HASH)

njit = numba.njit
