"""Observers: probes that record, and the rules that stop a run.

They are called by :func:`cosim.run.run` at every sample time (a fixed interval that is a whole
number of steps). Probes keep their samples in arrays that grow geometrically, so a run's memory
is what its samples take and nothing more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cosim.errors import InputError
from cosim.units import MMHG

QUANTITIES = ("A", "Q", "u", "P")
UNITS = {"A": "m^2", "Q": "m^3/s", "u": "m/s", "P": "Pa"}


@dataclass(frozen=True)
class Probe:
    """Records A, Q, u and P at position ``x`` [m] of a vessel."""

    name: str
    x: float
    vessel: str | None = None


def standard_probes(vessels) -> list[Probe]:
    """Probes ``<vessel>@x0`` .. ``<vessel>@x4`` at x = 0, L/4, L/2, 3L/4, L of every vessel
    (openBF's output points)."""
    return [Probe(f"{v.name}@x{i}", v.length * i / 4, v.name) for v in vessels for i in range(5)]


class SampleSeries:
    """Growable sample storage: times and (quantity, probe) values."""

    def __init__(self, n_probes: int, capacity: int = 1024):
        self.n = 0
        self._t = np.empty(capacity)
        self._v = np.empty((capacity, len(QUANTITIES), n_probes))

    def append(self, t: float, values: np.ndarray):
        if self.n == self._t.shape[0]:
            self._t = np.resize(self._t, 2 * self.n)
            self._v = np.concatenate((self._v, np.empty_like(self._v)), axis=0)
        self._t[self.n] = t
        self._v[self.n] = values
        self.n += 1

    @property
    def t(self) -> np.ndarray:
        return self._t[:self.n]

    def values(self, quantity: str) -> np.ndarray:
        """(samples, probes) array of one quantity."""
        return self._v[:self.n, QUANTITIES.index(quantity), :]


class StopRule:
    """Decides, after each sample, whether the run is over."""

    reason = ""

    def check(self, t: float, series: SampleSeries) -> bool:  # pragma: no cover - interface
        raise NotImplementedError

    def report(self) -> dict:
        return {}


@dataclass
class StopAtTime(StopRule):
    """Stop at time ``t_end`` [s]."""

    t_end: float

    def __post_init__(self):
        if not (math.isfinite(self.t_end) and self.t_end > 0):
            raise InputError("end time must be positive", key="t_end", value=self.t_end)

    def check(self, t, series):
        if t >= self.t_end * (1 - 1e-12):
            self.reason = f"reached t_end = {self.t_end:g} s"
            return True
        return False


@dataclass
class StopAfterCycles(StopRule):
    """Stop after ``cycles`` cardiac cycles of length ``period`` [s]."""

    period: float
    cycles: int

    def __post_init__(self):
        if not (math.isfinite(self.period) and self.period > 0):
            raise InputError("cardiac period must be positive", key="period", value=self.period)
        if not (isinstance(self.cycles, int) and self.cycles >= 1):
            raise InputError("number of cycles must be a positive integer", key="cycles",
                             value=self.cycles)

    def check(self, t, series):
        if t >= self.cycles * self.period * (1 - 1e-12):
            self.reason = f"ran {self.cycles} cycles"
            return True
        return False


@dataclass
class PeriodicState(StopRule):
    """Stop when the probed pressure repeats from one cycle to the next.

    After each complete cycle ``k`` the change ``delta_k`` between cycles ``k`` and ``k - 1`` is,
    over the probes used (all, or those named in ``probes``):

    * ``metric="relative"`` (default): ``max |P_k(t) - P_{k-1}(t)| / (max P_k - min P_k)``,
      relative to the pulse pressure;
    * ``metric="rms_mmHg"`` (openBF's criterion): the largest RMS over the cycle of
      ``P_k(t) - P_{k-1}(t)``, in mmHg.

    The run stops when ``delta_k <= tolerance``, or after ``max_cycles`` without (the summary
    says so).
    """

    period: float
    tolerance: float = 1e-3
    max_cycles: int = 50
    min_cycles: int = 2
    metric: str = "relative"
    probes: tuple = ()
    history: list = field(default_factory=list)
    converged: bool = False
    _samples_per_cycle: int = 0
    _use: object = None

    def __post_init__(self):
        if not (math.isfinite(self.period) and self.period > 0):
            raise InputError("cardiac period must be positive", key="period", value=self.period)
        if not (math.isfinite(self.tolerance) and self.tolerance > 0):
            raise InputError("periodic-state tolerance must be positive", key="tolerance",
                             value=self.tolerance)
        if not (isinstance(self.max_cycles, int) and self.max_cycles >= 2):
            raise InputError("max_cycles must be an integer >= 2", key="max_cycles",
                             value=self.max_cycles)
        if self.metric not in ("relative", "rms_mmHg"):
            raise InputError("unknown periodic-state metric", key="metric", value=self.metric,
                             allowed="relative, rms_mmHg")

    def bind(self, sample_interval: float, probe_names: list[str] | None = None):
        m = self.period / sample_interval
        if abs(m - round(m)) > 1e-6 * m:
            raise InputError("the cardiac period is not a whole number of sample intervals",
                             key="sample_interval", value=sample_interval,
                             allowed=f"a divisor of the period {self.period:g} s")
        self._samples_per_cycle = int(round(m))
        if self.probes and probe_names is not None:
            missing = [p for p in self.probes if p not in probe_names]
            if missing:
                raise InputError("periodic-state probe not recorded", key="probes",
                                 value=missing[0], allowed=", ".join(probe_names))
            self._use = np.array([probe_names.index(p) for p in self.probes])

    def check(self, t, series):
        m = self._samples_per_cycle
        # series holds the sample at t = 0 first, so cycle k ends at index k m.
        if series.n < 1 or (series.n - 1) % m != 0 or series.n - 1 < m:
            return False
        k = (series.n - 1) // m
        if k < 2:
            return False
        P = series.values("P")
        if self._use is not None:
            P = P[:, self._use]
        cur = P[(k - 1) * m + 1:k * m + 1]
        prev = P[(k - 2) * m + 1:(k - 1) * m + 1]
        if self.metric == "relative":
            span = np.maximum(cur.max(axis=0) - cur.min(axis=0), 1e-12)
            delta = float(np.max(np.abs(cur - prev).max(axis=0) / span))
        else:
            delta = float(np.max(np.sqrt(np.mean((cur - prev) ** 2, axis=0)))) / MMHG
        self.history.append(delta)
        if k >= self.min_cycles and delta <= self.tolerance:
            self.converged = True
            self.reason = (f"periodic state after {k} cycles (change {delta:.3g} <= "
                           f"{self.tolerance:g}{' mmHg' if self.metric != 'relative' else ''})")
            return True
        if k >= self.max_cycles:
            self.reason = (f"no periodic state after {k} cycles (last change {delta:.3g} > "
                           f"{self.tolerance:g})")
            return True
        return False

    def report(self):
        return {"periodic_state_reached": self.converged,
                "cycle_to_cycle_change": self.history[-1] if self.history else None,
                "cycle_to_cycle_history": list(self.history),
                "periodic_metric": self.metric,
                "tolerance": self.tolerance}
