"""The kernels' warm-up: compile (or load from numba's cache) every kernel a run uses, before
the first run needs them. ``python -m cosim.app.warmup`` is the set-up's compile step."""

from __future__ import annotations

from pathlib import Path

import numba

from cosim.io.csv_text import csv_rows
from cosim.model.boundary_conditions import RCR, Closed, Flow, Resistance
from cosim.model.network import Network
from cosim.model.vessel import Vessel
from cosim.numerics.stepper import advance
from cosim.physics.blood import Blood
from cosim.solve.initial_state import apply_mean_flow_state
from cosim.solve.observers import Probe, StopAtTime
from cosim.solve.run_loop import run
from cosim.solve.solver import NetworkSolver, VesselSolver
from cosim.solve.threads import max_threads

COMPILE_NOTE = "compiling kernels, once per machine, ~20-60 s (longer on a busy machine)"


def cache_is_warm() -> bool:
    """Whether the cache holds the stepping kernel compiled from *this* checkout's sources for
    this CPU (else the first run compiles).

    numba files a cache entry under the source's folder path and checks the source file's
    time stamp and the CPU when loading it: an entry of another checkout (same sources, other
    folder), of an older file or of another CPU is not used, so it does not count here."""
    try:
        index = advance._cache._cache_file._load_index()   # {} if the source stamp differs
        from numba.core.registry import cpu_target
        magic = cpu_target.target_context.codegen().magic_tuple()
        return any(key[1] == magic for key in index)
    except AttributeError:      # numba's cache internals changed: look for the index file
        from numba.core.caching import _CacheLocator
        folder = _CacheLocator.get_suitable_cache_subpath(advance.py_func.__code__.co_filename)
        return any((Path(numba.config.CACHE_DIR) / folder).glob("stepper.advance-*.nbi"))


def warm_up() -> float:
    """Compile (or load from the cache) every kernel a run uses, by running a tiny artery
    network with a junction, an RCR end and probes (once on one thread, once on two), and a
    tiny vein; returns the wall time [s]."""
    import math
    import time

    t0 = time.perf_counter()
    a = math.pi * 0.002**2
    vessels = [Vessel.artery(n, 0.02, 2e-3, a, 2e7) for n in ("p", "d1", "d2")]
    net = Network.from_nodes(vessels, [("in", "j"), ("j", "o1"), ("j", "o2")],
                             {"in": Flow(2e-6), "o1": RCR(5e7, 5e8, 2e-10),
                              "o2": Resistance(5e8)})
    for order in (1, 2):      # the second on two threads: compiles the parallel stage too
        solver = NetworkSolver(net, Blood(), order=order, limiter="mc",
                               threads=min(order, max_threads()))
        apply_mean_flow_state(solver, None)
        run(solver, probes=[Probe("m", 0.01, "d1")], stop=StopAtTime(2e-3), sample_interval=1e-3)
    vein = Vessel.vein("v", 0.02, 2e-3, 1e-4, 50.0)
    VesselSolver(vein, Blood(), Flow(1e-7), Closed(), order=1).advance_chunk(5)
    csv_rows([[1.0]])   # the results' number formatter (compiled)
    return time.perf_counter() - t0


if __name__ == "__main__":  # `python -m cosim.app.warmup`: the set-up compiles the kernels once
    from cosim.app.progress import heartbeat

    def say(msg):
        print(msg, flush=True)

    warm = cache_is_warm()
    say("kernels: compiled already (loading them from the cache)" if warm else COMPILE_NOTE)
    with heartbeat(say, "loading" if warm else "compiling", every=10.0):
        took = warm_up()
    say(f"kernels ready in {took:.1f} s")
