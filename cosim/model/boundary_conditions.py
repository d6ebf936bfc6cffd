"""Conditions at vessel ends (paper, section "Boundary Conditions") and the waveforms that drive them.

One condition per end (ERRATA item 7); the outgoing characteristic supplies the rest
(:mod:`cosim.numerics.ends` states the equations). Any condition may be used at either end;
flows and velocities are positive in the direction of increasing ``x``.

============================  =========================================================
``Flow(waveform)``            prescribed ``Q(t)`` [m^3/s]
``Pressure(waveform)``        prescribed ``p(t)`` [Pa]
``Area(waveform)``            prescribed ``A(t)`` [m^2]
``Velocity(waveform)``        prescribed ``u(t)`` [m/s]; ``Closed()`` is ``u = 0``
``NonReflecting()``           absorbing end: the incoming characteristic keeps its initial value
``Reflection(R_t)``           openBF's reflection outlet (``R_t = 0``: absorbing)
``Resistance(R, P_out)``      terminal resistance (`eq:bound_FEM`)
``RCR(R_p, R_d, C, P_out)``   three-element Windkessel (`eq:RCR_PC`, `eq:alg_RA_solve_Av`),
                              integrated exactly; ``P_C0`` is the initial capacitor pressure
``Periodic()``                the two ends are joined (both ends; for verification)
============================  =========================================================

Each kind's record (its scenario keys, warm-start rule and line of the format reference) is
in :mod:`cosim.model.end_kinds`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from cosim.core.errors import InputError
from cosim.numerics import codes


class Waveform:
    """A function of time [s] evaluated on arrays of times."""

    period: float | None = None

    def __call__(self, t: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass(frozen=True)
class Constant(Waveform):
    value: float

    def __post_init__(self):
        if not math.isfinite(self.value):
            raise InputError("constant value is not finite", value=self.value)

    def __call__(self, t):
        return np.full(np.shape(t), float(self.value))


class FunctionWaveform(Waveform):
    """A user function ``f(t)`` of an array of times; its values are checked to be finite."""

    def __init__(self, f: Callable[[np.ndarray], np.ndarray], name: str = "function",
                 period: float | None = None):
        self.f, self.name, self.period = f, name, period

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        v = np.broadcast_to(np.asarray(self.f(t), dtype=float), t.shape)
        if not np.all(np.isfinite(v)):
            bad = t[~np.isfinite(v)][0]
            raise InputError(f"waveform {self.name} is not finite at t = {bad:.6g} s")
        return v


class PeriodicTable(Waveform):
    """A periodic waveform from a table of one period, linearly interpolated.

    ``t`` must be strictly increasing and finite, ``values`` finite. The period is
    ``t[-1] - t[0]`` and the table must close: ``values[-1] == values[0]`` within ``rtol`` of the
    waveform's range (a table that does not close has a jump at every cycle). With
    ``closed=False`` the last sample is taken to be one step before the period's end instead,
    and the period is ``t[-1] - t[0] + (t[1] - t[0])``.
    """

    def __init__(self, t, values, *, source: str = "table", closed: bool = True,
                 rtol: float = 1e-3, check_closure: bool = True):
        t = np.asarray(t, dtype=float)
        v = np.asarray(values, dtype=float)
        if t.ndim != 1 or v.shape != t.shape or t.size < 2:
            raise InputError("a waveform table needs two columns of equal length (>= 2 rows)",
                             source=source)
        for name, arr in (("time", t), ("value", v)):
            if not np.all(np.isfinite(arr)):
                row = int(np.flatnonzero(~np.isfinite(arr))[0]) + 1
                raise InputError(f"{name} in row {row} is not a number", source=source,
                                 value=float(arr[row - 1]), allowed="finite numbers")
        d = np.diff(t)
        if np.any(d <= 0):
            row = int(np.flatnonzero(d <= 0)[0]) + 2
            raise InputError(f"times are not strictly increasing at row {row}", source=source,
                             value=float(t[row - 1]), allowed="strictly increasing times")
        if closed:
            span = float(np.ptp(v)) or max(abs(float(v[0])), 1e-300)
            if check_closure and abs(v[-1] - v[0]) > rtol * span:
                raise InputError(
                    "the table is not periodic: its last value differs from its first by "
                    f"{abs(v[-1] - v[0]):.4g} (more than {rtol:g} of its range)", source=source,
                    value=float(v[-1]), allowed=f"a last row equal to the first ({v[0]:.6g})")
            self.t, self.v = t, v
        else:
            self.t = np.append(t, t[-1] + d[0])
            self.v = np.append(v, v[0])
        self.t0 = float(self.t[0])
        self.period = float(self.t[-1] - self.t[0])
        self.source = source

    @classmethod
    def from_file(cls, path: str | Path, *, scale: float = 1.0, closed: bool | None = None,
                  time_scale: float = 1.0, check_closure: bool = True):
        """Read two whitespace- or comma-separated columns ``t, value`` (``#`` comments).

        ``scale`` and ``time_scale`` convert to SI. If ``closed`` is None the table is taken as
        closed when its last value repeats its first, and as open otherwise (openBF's inlet files
        are of both kinds).
        """
        path = Path(path)
        if not path.is_file():
            raise InputError("inflow table not found", source=str(path))
        try:
            text = path.read_text().replace(",", " ")
        except (OSError, ValueError) as err:     # unreadable, or not text
            raise InputError(f"cannot read the table: {err}", source=str(path)) from None
        lines = [(k + 1, ln.split()) for k, ln in enumerate(text.splitlines())
                 if ln.strip() and not ln.lstrip().startswith("#")]
        for line, r in lines:
            if len(r) != 2:
                raise InputError(f"line {line} has {len(r)} column(s)", source=str(path),
                                 allowed="two columns: time, value")
        try:
            data = np.array([[float(x) for x in r] for _, r in lines], dtype=float)
        except (ValueError, IndexError) as err:
            raise InputError(f"cannot read two numeric columns: {err}", source=str(path)) from None
        if data.ndim != 2 or data.shape[0] < 2 or data.shape[1] < 2:
            raise InputError("a waveform table needs two columns and at least two rows",
                             source=str(path))
        t, v = data[:, 0] * time_scale, data[:, 1] * scale
        if closed is None:
            span = float(np.ptp(v)) or 1.0
            closed = abs(v[-1] - v[0]) <= 1e-3 * span
        return cls(t, v, source=str(path), closed=closed, check_closure=check_closure)

    def __call__(self, t):
        tt = np.mod(np.asarray(t, dtype=float) - self.t0, self.period) + self.t0
        return np.interp(tt, self.t, self.v)


def as_waveform(w) -> Waveform:
    if isinstance(w, Waveform):
        return w
    if callable(w):
        return FunctionWaveform(w)
    return Constant(float(w))


class EndCondition:
    """Base of the vessel-end conditions: what the compiled stepper needs to know of one."""

    kind: int = 0
    waveform: Waveform | None = None

    def parameters(self) -> np.ndarray:
        return np.zeros(4)

    def initial_state(self) -> np.ndarray:
        return np.zeros(4)

    def describe(self) -> str:
        return type(self).__name__


def _positive(cls, name, value, unit):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InputError(f"{cls} {name} must be positive", key=name, value=value,
                         allowed=f"> 0 [{unit}]")


def _finite(cls, name, value, unit):
    if not (isinstance(value, (int, float)) and math.isfinite(value)):
        raise InputError(f"{cls} {name} must be a finite number", key=name, value=value,
                         allowed=f"a number [{unit}]")


class _Prescribed(EndCondition):
    def __init__(self, waveform):
        self.waveform = as_waveform(waveform)

    def describe(self):
        return f"{type(self).__name__}({getattr(self.waveform, 'source', type(self.waveform).__name__)})"


class Flow(_Prescribed):
    """Prescribed flow Q(t) [m^3/s]."""
    kind = codes.END_FLOW


class Pressure(_Prescribed):
    """Prescribed pressure p(t) [Pa]."""
    kind = codes.END_PRESSURE


class Area(_Prescribed):
    """Prescribed area A(t) [m^2]."""
    kind = codes.END_AREA


class Velocity(_Prescribed):
    """Prescribed velocity u(t) [m/s]."""
    kind = codes.END_VELOCITY


def Closed() -> Velocity:
    """A closed end: u = 0."""
    return Velocity(0.0)


class NonReflecting(EndCondition):
    """Absorbing end: the incoming characteristic keeps the value it has in the initial state."""
    kind = codes.END_NONREFLECTING


class Reflection(EndCondition):
    """openBF's reflection outlet: the incoming characteristic's change is ``-R_t`` times the
    outgoing one's (``R_t = 0``: absorbing; ``R_t = 1``: a closed end)."""
    kind = codes.END_REFLECTION

    def __init__(self, R_t: float):
        if not (isinstance(R_t, (int, float)) and math.isfinite(R_t) and -1 <= R_t <= 1):
            raise InputError("reflection coefficient out of range", key="Rt", value=R_t,
                             allowed="-1 <= R_t <= 1")
        self.R_t = float(R_t)

    def parameters(self):
        p = np.zeros(4)
        p[codes.PAR_RT] = self.R_t
        return p

    def describe(self):
        return f"Reflection(R_t={self.R_t:g})"


class Periodic(EndCondition):
    """Joins the vessel's two ends (use at both ends)."""
    kind = codes.END_PERIODIC


class Resistance(EndCondition):
    """Terminal resistance R [Pa s/m^3] to the pressure P_out [Pa]: p = P_out + R q."""
    kind = codes.END_RESISTANCE

    def __init__(self, R: float, P_out: float = 0.0):
        _positive("resistance", "R", R, "Pa s/m^3")
        _finite("resistance", "P_out", P_out, "Pa")
        self.R, self.P_out = float(R), float(P_out)

    def parameters(self):
        p = np.zeros(4)
        p[codes.PAR_R], p[codes.PAR_POUT] = self.R, self.P_out
        return p

    def describe(self):
        return f"Resistance(R={self.R:.4g} Pa s/m^3, P_out={self.P_out:.4g} Pa)"


class RCR(EndCondition):
    """Three-element Windkessel: R_p, R_d [Pa s/m^3], C [m^3/Pa], P_out [Pa].

    ``p = P_C + R_p q`` and ``C dP_C/dt = q - (P_C - P_out)/R_d``; the capacitor starts at
    ``P_C0`` [Pa] (default ``P_out``; the paper's `eq:RCR_PC` starts from 0).
    """
    kind = codes.END_RCR

    def __init__(self, R_p: float, R_d: float, C: float, P_out: float = 0.0,
                 P_C0: float | None = None):
        _positive("RCR", "R_d", R_d, "Pa s/m^3")
        _positive("RCR", "C", C, "m^3/Pa")
        if not (isinstance(R_p, (int, float)) and math.isfinite(R_p) and R_p >= 0):
            raise InputError("RCR R_p must be >= 0", key="R_p", value=R_p, allowed=">= 0 [Pa s/m^3]")
        _finite("RCR", "P_out", P_out, "Pa")
        self.R_p, self.R_d, self.C, self.P_out = float(R_p), float(R_d), float(C), float(P_out)
        self.P_C0 = self.P_out if P_C0 is None else float(P_C0)
        _finite("RCR", "P_C0", self.P_C0, "Pa")

    def parameters(self):
        p = np.zeros(4)
        p[codes.PAR_R], p[codes.PAR_RD] = self.R_p, self.R_d
        p[codes.PAR_C], p[codes.PAR_POUT] = self.C, self.P_out
        return p

    def initial_state(self):
        s = np.zeros(4)
        s[codes.ST_PC] = self.P_C0
        return s

    def describe(self):
        return (f"RCR(R_p={self.R_p:.4g}, R_d={self.R_d:.4g} Pa s/m^3, C={self.C:.4g} m^3/Pa, "
                f"P_out={self.P_out:.4g} Pa)")


def mean_of(waveform, period: float | None) -> float | None:
    """The mean of a waveform over its period (or ``period``); None if it has none."""
    if isinstance(waveform, Constant):
        return float(waveform.value)
    T = getattr(waveform, "period", None) or period
    if T is None:
        return None
    t = np.linspace(0.0, T, 4001)
    return float(np.trapezoid(waveform(t), t) / T)
