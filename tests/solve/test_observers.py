"""Probes, stopping rules, time keeping and memory of long runs."""

import math
import tracemalloc

import numpy as np
import pytest

from cosim.model.boundary_conditions import RCR, Flow, PeriodicTable
from cosim.solve.observers import PeriodicState, Probe, StopAfterCycles, StopAtTime
from cosim.physics.blood import Blood
from cosim.solve.run_loop import run
from cosim.solve.solver import VesselSolver
from cosim.model.vessel import Vessel

BLOOD = Blood()


def _inflow(period=0.5):
    t = np.linspace(0, period, 101)
    return PeriodicTable(t, 1e-6 + 4e-6 * np.sin(np.pi * t / period) ** 4)


def _solver(order=1, dt=None):
    v = Vessel.artery("a", 0.05, 2.5e-3, math.pi * 0.002**2, 2e7)
    return VesselSolver(v, BLOOD, Flow(_inflow()), RCR(5e7, 5e8, 2e-10), order=order, dt=dt)


def test_time_is_t0_plus_n_dt_and_samples_fall_on_steps():
    s = _solver(dt=2e-5)
    res = run(s, probes=[Probe("mid", 0.025)], stop=StopAtTime(0.3), sample_interval=1e-3)
    assert res.series.t[-1] == 0.3 or abs(res.series.t[-1] - 0.3) < 1e-15
    np.testing.assert_array_equal(res.series.t, np.arange(301) * 50 * 2e-5)


def test_stop_after_cycles_and_last_cycle():
    res = run(_solver(), probes=[Probe("mid", 0.025)], stop=StopAfterCycles(0.5, 3),
              sample_interval=1e-3, period=0.5)
    assert res.series.t[-1] == pytest.approx(1.5)
    sl = res.last_cycle()
    assert res.series.t[sl][0] == pytest.approx(1.0) and res.series.t[sl][-1] == pytest.approx(1.5)


def test_periodic_state_detection():
    stop = PeriodicState(0.5, tolerance=1e-4, max_cycles=40)
    res = run(_solver(), probes=[Probe("mid", 0.025)], stop=stop, sample_interval=1e-3,
              period=0.5)
    assert stop.converged and stop.history[-1] <= 1e-4
    assert all(a > b for a, b in zip(stop.history[:3], stop.history[1:4]))   # contracts
    P = res.series.values("P")[:, 0]
    m = 500
    last, prev = P[-m:], P[-2 * m:-m]
    assert np.max(np.abs(last - prev)) / np.ptp(last) <= 1e-4


def test_periodic_state_gives_up_after_max_cycles():
    stop = PeriodicState(0.5, tolerance=1e-12, max_cycles=3)
    run(_solver(), probes=[Probe("mid", 0.025)], stop=stop, sample_interval=1e-3, period=0.5)
    assert not stop.converged and "no periodic state after 3 cycles" in stop.reason


def test_probe_positions_interpolate_cells_and_ends():
    s = _solver()
    s.advance(2000)
    A, Q, u, P = s.sample_at([0.0, s.vessel.x[3], s.vessel.length])
    assert A[1] == s.A[3] and Q[1] == s.Q[3]
    (al, ul), (ar, ur) = s.end_states()
    assert A[0] == al and Q[2] == pytest.approx(ar * ur)


def test_memory_does_not_grow_with_run_length_beyond_samples():
    def peak(t_end):
        s = _solver()
        tracemalloc.start()
        res = run(s, probes=[Probe("mid", 0.025)], stop=StopAtTime(t_end), sample_interval=1e-3)
        _, pk = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return pk, res.series.n

    run(_solver(), probes=[Probe("mid", 0.025)], stop=StopAtTime(0.01), sample_interval=1e-3)
    p1, n1 = peak(1.0)
    p2, n2 = peak(4.0)
    per_sample = 8 * (1 + 4)           # t and A, Q, u, P of one probe
    # geometric growth may hold up to 2x the samples during a resize, plus fixed overhead
    assert p2 - p1 <= 3 * per_sample * (n2 - n1) + 64_000, (p1, p2)
