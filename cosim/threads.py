"""How many threads a network solver steps on.

A step's third phase (every vessel's fluxes and update) runs vessel blocks on numba's threads
(:func:`cosim.numerics.stepper.stage_threads`); the ends and junctions between stay on one
thread. Starting a parallel region costs a few microseconds, so small networks step on one
thread. A process that already runs one solver per core (a cohort) asks for one thread.
"""

from __future__ import annotations

import os

from cosim.errors import InputError

#: below this many cells per thread the parallel region costs more than it saves
MIN_CELLS_PER_THREAD = 2000


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:          # not on Linux
        return os.cpu_count() or 1


def max_threads() -> int:
    """numba's thread pool size (``NUMBA_NUM_THREADS``, default: the cores)."""
    import numba
    return int(numba.config.NUMBA_NUM_THREADS)


def threads_for(cells: int, requested: int | str | None) -> int:
    """The threads a network of ``cells`` cells steps on: ``requested`` (an int), or with
    ``None``/``"auto"`` one thread per MIN_CELLS_PER_THREAD cells, at most the cores."""
    cap = max_threads()
    if requested is None or requested == "auto":
        return max(1, min(cap, available_cores(), cells // MIN_CELLS_PER_THREAD))
    if isinstance(requested, bool) or not isinstance(requested, int) or not 1 <= requested <= cap:
        raise InputError("unsupported number of threads", key="threads", value=requested,
                         allowed=f"'auto' or an integer from 1 to {cap} (NUMBA_NUM_THREADS)")
    return requested
