"""Observers: probes that record, and the rules that stop a run.

They are called by :func:`cosim.solve.run_loop.run` at every sample time (a fixed interval that is a whole
number of steps). Probes keep their samples in arrays that grow geometrically, and on disk
beyond a size (:class:`SampleSeries`), so a long run's memory stays bounded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cosim.core.errors import InputError
from cosim.core.files import TMP_PREFIX
from cosim.core.units import MMHG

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
    """Growable sample storage: times and (quantity, probe) values.

    Row ``j`` holds ``t_j`` and the values of A, Q, u, P at every probe. The rows live in memory
    up to ``memory_limit`` bytes; beyond, they move to a file in ``spill_dir`` (default: the
    system's temporary folder; the file is named ``.cosim-tmp-series-*`` and removed by
    :meth:`close` or when the series is garbage-collected) and are read back through a memory
    map, so a long run's memory stays bounded while its whole history is kept.
    """

    MEMORY_LIMIT = 256 * 2**20
    _BUFFER_ROWS = 4096

    def __init__(self, n_probes: int, capacity: int = 1024, *,
                 memory_limit: int = MEMORY_LIMIT, spill_dir=None):
        self.n = 0
        self.n_probes = n_probes
        self._width = 1 + len(QUANTITIES) * n_probes
        self._limit = int(memory_limit)
        self._spill_dir = spill_dir
        cap = max(1, min(capacity, self._limit // (8 * self._width) or 1))
        self._rows = np.empty((cap, self._width))
        self._file = None          # the spill file, once the rows no longer fit
        self._on_disk = 0          # rows already in the file
        self._map = None           # cached memory map of all rows (valid for self.n rows)

    @property
    def on_disk(self) -> bool:
        return self._file is not None

    @property
    def path(self):
        """The spill file (None while the samples are in memory)."""
        return None if self._file is None else self._file.name

    def append(self, t: float, values: np.ndarray):
        if self._file is None:
            if self.n == self._rows.shape[0]:
                if 2 * self._rows.nbytes <= self._limit:
                    self._rows = np.concatenate((self._rows, np.empty_like(self._rows)), axis=0)
                else:
                    self._spill()
            if self._file is None:
                row = self._rows[self.n]
            else:
                row = self._rows[self.n - self._on_disk]
        else:
            if self.n - self._on_disk == self._rows.shape[0]:
                self._flush()
            row = self._rows[self.n - self._on_disk]
        row[0] = t
        row[1:] = np.asarray(values).reshape(-1)
        self.n += 1
        self._map = None

    def _spill(self):
        import tempfile
        import weakref

        self._file = tempfile.NamedTemporaryFile(prefix=TMP_PREFIX + "series-", suffix=".bin",
                                                 dir=self._spill_dir, delete=False)
        self._finalizer = weakref.finalize(self, _remove_file, self._file)
        self._file.write(self._rows[:self.n].tobytes())
        self._on_disk = self.n
        self._rows = np.empty((min(self._BUFFER_ROWS, self._rows.shape[0]), self._width))

    def _flush(self):
        k = self.n - self._on_disk
        if k:
            self._file.write(self._rows[:k].tobytes())
            self._on_disk = self.n
        self._file.flush()

    def _all(self) -> np.ndarray:
        if self._file is None:
            return self._rows[:self.n]
        if self._map is None:
            self._flush()
            if self.n == 0:
                return self._rows[:0]
            self._map = np.memmap(self._file.name, dtype=np.float64, mode="r",
                                  shape=(self.n, self._width))
        return self._map

    @property
    def t(self) -> np.ndarray:
        return self._all()[:, 0]

    def rows(self, start: int, stop: int) -> np.ndarray:
        """Rows ``start`` .. ``stop - 1``: (rows, 1 + 4 probes) of t, then A, Q, u, P of every
        probe (quantity-major)."""
        return np.asarray(self._all()[start:stop])

    def values(self, quantity: str) -> np.ndarray:
        """(samples, probes) array of one quantity."""
        i = QUANTITIES.index(quantity)
        return self._all()[:, 1 + i * self.n_probes:1 + (i + 1) * self.n_probes]

    def close(self):
        """Remove the spill file (the samples are gone after this)."""
        if self._file is not None:
            self._map = None
            self._finalizer()


def _remove_file(f):
    import os
    f.close()
    try:
        os.unlink(f.name)
    except OSError:
        pass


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
