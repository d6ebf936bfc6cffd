"""The run loop: step the solver between sample times, record, and stop by rule.

Sample times are ``t0 + j * sample_interval``; each interval is a whole number of steps (an
automatic step is chosen to divide it, a fixed one must). After each interval the probes record
and the stop rule decides. A numerical failure stops the run; what was recorded until then is
kept on the exception (``err.partial``) so that nothing already computed is lost.

The solver advances in chunks of samples up to the stop rule's next check (at most 1000 samples
and ``CHUNK_CELL_STEPS`` cell-steps): a chunk is also the unit that is redone with a smaller step
when the CFL limit would be broken, so its bounds depend on the run alone, never on the wall
time, and a run gives the same numbers on a busy and on an idle machine (tested). Each chunk is
advanced in pieces of about ``chunk_seconds`` of wall time (from the steps per second measured
so far), and between two pieces, well within a second, the run reports progress and sees a
request to stop (``should_stop``: an interrupt), as it does before each FMU component starts.
An interrupted run returns with status ``interrupted`` and the samples so far. A chunk holds at
most ``CHUNK_VALUES`` recorded values, and ``recorded`` (a callback) sees every chunk once its
samples are in the series: the results' writer keeps what is left to write at a stop small.

Status of a result: ``ok``; ``no_periodic_state`` (ran to its last cycle without reaching the
requested periodic state); ``interrupted``; ``failed`` (numerical failure, raised).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from cosim.core.version import __version__
from cosim.core.errors import InputError, NumericalError
from cosim.solve.coupling import ComponentSeries
from cosim.solve.observers import PeriodicState, Probe, SampleSeries, StopRule
from cosim.solve.solver import NetworkSolver

ProgressCallback = Callable[[dict], None]

COMPLETE = ("ok", "no_periodic_state")
"""Statuses of a run that reached its end (its last-cycle waveforms are meaningful)."""

FIRST_CHUNK_CELL_STEPS = 2e6
"""Cell-steps of the first piece, before the speed is measured (a few ms on one core)."""

CHUNK_CELL_STEPS = 2e8
"""Most cell-steps of one chunk (the unit of a CFL redo): a few seconds on one core."""

CHUNK_VALUES = 2e5
"""Most recorded values (samples x (1 + 4 probes + component variables)) of one chunk: the
samples of a chunk reach the series (and the files of an interrupted run) together, so this
bounds what is left to write when a run is stopped."""

FIRST_PIECE_STEPS = 50
"""Most steps of the first piece, before the speed is measured: a step of a network of FMUs
costs far more than its cells say (40 FMU ends: about 0.5 ms)."""


@dataclass
class RunResult:
    """What a run produced: samples, the stop rule's verdict, counters and timings."""

    solver: NetworkSolver
    probes: list[Probe]
    series: SampleSeries
    stop: StopRule
    sample_interval: float
    period: float | None
    wall_time: float
    status: str = "ok"
    error: str | None = None
    extra: dict = field(default_factory=dict)
    components: ComponentSeries | None = None   # the components' recorded variables

    def last_cycle(self) -> slice:
        """Sample indices of the last complete cardiac cycle (the whole run if no period)."""
        n = self.series.n
        if self.period is None:
            return slice(0, n)
        m = int(round(self.period / self.sample_interval))
        if n - 1 < m:
            return slice(0, n)
        return slice(n - 1 - m, n)

    def probe(self, name: str) -> dict:
        j = [p.name for p in self.probes].index(name)
        return {"t": self.series.t, **{q: self.series.values(q)[:, j] for q in ("A", "Q", "u", "P")}}

    def summary(self) -> dict:
        s = self.solver
        t_end = float(self.series.t[-1]) if self.series.n else s.t
        d = {
            "status": self.status,
            "error": self.error,
            "stop_reason": self.stop.reason,
            "t_end_s": t_end,
            "cycles_run": (t_end / self.period) if self.period else None,
            "period_s": self.period,
            "wall_time_s": self.wall_time,
            "scheme": {"order": s.order, "limiter": s.limiter if s.order == 2 else None,
                       "cfl_target": None if s.fixed_dt else s.cfl, "cfl_limit": s.cfl_limit,
                       "fixed_dt": s.fixed_dt},
            "counters": s.counters(),
            "network": {"vessels": len(s.names), "junctions": len(s.network.junctions),
                        "cells": int(s.off[-1])},
            "vessels": [{"name": v.name, "length_m": v.length, "cells": v.n_cells, "dx_m": v.dx,
                         "law": v.law.name} for v in s.network.vessels],
            "sample_interval_s": self.sample_interval,
            "samples": self.series.n,
            "versions": _versions(),
        }
        d.update(self.stop.report())
        d.update(self.extra)
        return d


def _versions() -> dict:
    import numba
    import numpy
    import platform
    import scipy
    return {"cosim": __version__, "python": platform.python_version(), "numpy": numpy.__version__,
            "numba": numba.__version__, "scipy": scipy.__version__}


def steps_per_interval(solver: NetworkSolver, interval: float) -> int:
    """Make the step divide the sample interval; returns the steps per interval."""
    if not (math.isfinite(interval) and interval > 0):
        raise InputError("sample interval must be positive", key="sample_interval", value=interval)
    if solver.fixed_dt:
        m = interval / solver.dt
        if abs(m - round(m)) > 1e-6 * m or round(m) < 1:
            raise InputError(
                "the sample interval is not a whole number of time steps", key="sample_interval",
                value=interval, allowed=f"a multiple of dt = {solver.dt:g} s")
        return int(round(m))
    m = max(1, math.ceil(interval / solver.dt * (1 - 1e-12)))
    solver.set_dt(interval / m, counted=False)
    return m


def run(solver: NetworkSolver, *, probes: list[Probe], stop: StopRule, sample_interval: float,
        period: float | None = None, progress: ProgressCallback | None = None,
        progress_every: float = 1.0, should_stop: Callable[[], str | None] | None = None,
        chunk_seconds: float = 0.1, spill_dir=None,
        memory_limit: int = SampleSeries.MEMORY_LIMIT,
        recorded: Callable[[RunResult], None] | None = None) -> RunResult:
    """Run a fresh solver (at t = 0) until the stop rule says so. See the module doc.

    ``should_stop()`` is asked between chunks; a non-empty answer (e.g. ``"SIGINT"``) ends the
    run with status ``interrupted``. ``spill_dir`` and ``memory_limit`` go to the
    :class:`~cosim.solve.observers.SampleSeries` (probe histories beyond that size go to disk).
    ``recorded(result)`` is called after every chunk, once its samples are in ``result.series``
    (e.g. :class:`cosim.io.results.HistoryStream`, which writes them out as the run goes)."""
    if solver.n != 0 or solver.t_start != 0.0:
        raise InputError("run() starts from t = 0: give it a new solver", key="solver",
                         value=f"t = {solver.t:g} s")
    seen: set[str] = set()
    for p in probes:
        if p.name in seen:
            raise InputError(f"two probes are named {p.name!r}: the second would hide the "
                             "first's samples", key="probes", value=p.name,
                             allowed="a different name for each probe")
        seen.add(p.name)
    vidx = np.array([_vessel_of(solver, p) for p in probes], dtype=int)
    for p, i in zip(probes, vidx):
        L = solver.network.vessels[i].length
        if not (0.0 <= p.x <= L * (1 + 1e-12)):
            raise InputError(f"probe {p.name!r} lies outside vessel {solver.names[i]!r}",
                             key="x", value=p.x, allowed=f"0 <= x <= {L:g} m")
    if isinstance(stop, PeriodicState):
        stop.bind(sample_interval, [p.name for p in probes])
    m = steps_per_interval(solver, sample_interval)
    xs = np.array([p.x for p in probes])
    series = SampleSeries(len(probes), spill_dir=spill_dir, memory_limit=memory_limit)
    t_wall = time.perf_counter()
    last_report = t_wall - progress_every + 0.5     # the first report after about 0.5 s
    result = RunResult(solver, probes, series, stop, sample_interval, period, 0.0)

    plan = solver.probe_plan(vidx, xs)
    cseries = None
    started = True
    if solver.components:
        t0 = time.perf_counter()
        started = solver.start_components(should_stop)
        result.extra["phases_wall_s"] = {"start_components": time.perf_counter() - t0}
        if started:
            cseries = ComponentSeries(solver.component_variables)
            result.components = cseries
    values_per_sample = 1 + 4 * len(probes) + len(solver.component_variables)

    def record(t: float):
        """The sample at the current state (outside the compiled loop)."""
        series.append(t, solver.sample(plan))
        if cseries is not None:
            cseries.append(t, solver.coupling.sample_now())
    cells = max(int(solver.off[-1]), 1)
    speed = [FIRST_CHUNK_CELL_STEPS / chunk_seconds / cells]   # steps per wall second
    clock = [solver.steps_total, time.perf_counter()]

    measured = [False]

    def piece() -> int:
        """Steps of the next piece: about chunk_seconds of wall time (the first piece, before
        any speed is measured, at most FIRST_PIECE_STEPS)."""
        steps = max(1, int(speed[0] * chunk_seconds))
        return steps if measured[0] else min(steps, FIRST_PIECE_STEPS)

    def measure():
        now = time.perf_counter()
        steps = solver.steps_total - clock[0]
        if steps > 0 and now > clock[1]:
            speed[0] = steps / (now - clock[1])
            measured[0] = True
        clock[0], clock[1] = solver.steps_total, now

    def report(done: bool):
        nonlocal last_report
        now = time.perf_counter()
        if progress is not None and (done or now - last_report >= progress_every):
            last_report = now
            hist = getattr(stop, "history", None)
            progress({"t": solver.t, "wall": now - t_wall, "period": period,
                      "change": hist[-1] if hist else None, "steps": solver.steps_total,
                      "done": done})

    def between_pieces() -> bool:
        measure()
        report(False)
        return bool(should_stop is not None and should_stop())

    cycle = period or getattr(stop, "period", None)
    spc = int(round(cycle / sample_interval)) if cycle else None
    try:
        signal = should_stop() if should_stop is not None else None
        if started:             # (stopped during the FMUs' start-up: no sample, no step)
            record(solver.t)
        if signal:              # e.g. during the FMUs' start-up: not a step more
            result.status = "interrupted"
        while result.status != "interrupted":
            k = _samples_to_next_check(stop, series.n - 1, spc, sample_interval)
            k = min(k, max(1, int(CHUNK_CELL_STEPS / cells) // m),
                    max(1, int(CHUNK_VALUES // values_per_sample)))
            buf = np.empty((k, 4, len(probes)))
            cbuf = np.empty((k, len(solver.component_variables)))
            complete = False
            try:
                complete = solver.advance_chunk(k * m, plan, sample_interval, buf, cbuf,
                                                piece=piece, between=between_pieces)
            finally:  # keep what was sampled, also when the chunk failed or was stopped
                m = int(round(sample_interval / solver.dt))
                n0 = solver.chunk_start_n
                for j in range(min((solver.n - n0) // m, k)):
                    t_j = solver.t_start + (n0 + (j + 1) * m) * solver.dt
                    series.append(t_j, buf[j])
                    if cseries is not None:
                        cseries.append(t_j, cbuf[j])
            measure()
            if recorded is not None:
                recorded(result)
            if not complete:
                result.status = "interrupted"
            done = result.status == "interrupted" or stop.check(solver.t, series)
            report(done)
            signal = signal or (None if done or should_stop is None else should_stop())
            if signal:
                result.status = "interrupted"
            if done or result.status == "interrupted":
                break
        if result.status == "interrupted":
            signal = signal or (should_stop() if should_stop else None) or "a request"
            stop.reason = f"interrupted by {signal} at t = {solver.t:.6g} s"
            result.extra["interrupted_by"] = signal
    except NumericalError as err:
        result.wall_time = time.perf_counter() - t_wall
        result.status, result.error = "failed", str(err)
        stop.reason = "numerical failure"
        err.partial = result
        raise
    result.wall_time = time.perf_counter() - t_wall
    if result.status == "ok" and isinstance(stop, PeriodicState) and not stop.converged:
        result.status = "no_periodic_state"
    return result


def release_components(solver: NetworkSolver, threads: int = 16):
    """Free the FMU instances of the solver's components and remove their extracted files, in
    parallel threads (the removal is mostly waiting for the disk: 40 FMUs one after another
    take about a second on a busy machine, which an interrupted command should not wait).
    The solver cannot run its components after this; the instances' own finalizers, at the
    latest at exit, then find nothing left to do."""
    instances = [c.fmu.instance for c in getattr(solver, "components", ()) or ()
                 if getattr(c.fmu, "instance", None) is not None]
    if not instances:
        return
    solver.coupling.released = True     # the compiled loop holds the freed instances' pointers
    if len(instances) == 1:
        instances[0].close()
        return
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(min(threads, len(instances))) as pool:
        list(pool.map(lambda inst: inst.close(), instances))


def _samples_to_next_check(stop: StopRule, done: int, per_cycle: int | None,
                           interval: float) -> int:
    """Samples until the stop rule next needs to look: the end of the current cycle, the end
    time, or at most 1000 samples (to keep progress reports coming)."""
    limit = 1000
    if per_cycle:
        limit = per_cycle - done % per_cycle
    t_end = getattr(stop, "t_end", None)
    if t_end is None and hasattr(stop, "cycles"):
        t_end = stop.cycles * stop.period
    if t_end is not None:
        left = int(round(t_end / interval)) - done
        limit = min(limit, max(left, 1))
    return max(1, limit)


def _vessel_of(solver: NetworkSolver, probe: Probe) -> int:
    if probe.vessel is None:
        if len(solver.names) == 1:
            return 0
        raise InputError(f"probe {probe.name!r} does not say which vessel it is in",
                         key="vessel", allowed=", ".join(solver.names))
    return solver.network.index(probe.vessel)
