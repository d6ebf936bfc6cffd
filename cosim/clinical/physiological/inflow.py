"""The aortic-root inflow: a flow waveform (not a velocity: no water hammer), scaled to the
subject's cardiac output.

Shape (one period ``T = 1/HR``): ejection ``Q(t) = Q_max sin(pi t / T_e)^1.3`` for
``t < T_e`` with ``T_e = 0.37 sqrt(T / 1 s)`` s (left-ventricular ejection time falls with
heart rate; 0.33 s at 75 bpm, as Bazett-type LVET regressions), then a brief backflow at valve
closure, ``-0.06 Q_max exp(-((t - T_e - 0.025 s) / 0.012 s)^2)`` (3-5 % of the stroke volume,
as in the aortic flows of Alastruey et al. 2012 and Mynard & Smolich 2015), zero in diastole.
``Q_max`` is chosen so that the cycle mean is the cardiac output [m^3/s].
"""
from __future__ import annotations

import math

import numpy as np

from cosim.model.boundary_conditions import PeriodicTable

POINTS = 500


def ejection_time(period: float) -> float:
    return 0.37 * math.sqrt(period)


def shape(t: np.ndarray, period: float, ejection_scale: float = 1.0) -> np.ndarray:
    Te = ejection_time(period) * ejection_scale
    q = np.where(t < Te, np.maximum(np.sin(np.pi * np.clip(t, 0, Te) / Te), 0.0) ** 1.3, 0.0)
    q = q - 0.06 * np.exp(-((t - Te - 0.025) / 0.012) ** 2)
    return q


def root_flow(cardiac_output: float, period: float, source: str = "aortic root",
              ejection_scale: float = 1.0) -> PeriodicTable:
    """The inflow table [m^3/s] over one period, mean ``cardiac_output``; ``ejection_scale``
    multiplies ``T_e`` (1 in the calibrated model; the model-error cohort varies it)."""
    t = np.linspace(0.0, period, POINTS + 1)
    q = shape(t, period, ejection_scale)
    q[-1] = q[0]
    mean = np.trapezoid(q, t) / period
    return PeriodicTable(t, q * (cardiac_output / mean), source=source)
