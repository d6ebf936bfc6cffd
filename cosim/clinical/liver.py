"""Algorithm 3's liver circuit: the shipped liver FMU driven by the hepatic-artery pressure.

The FMU (``fmus/fmi2/Cosim_Organs_Liver.fmu``, three lobes, ``docs/organ-models.md``) is
instantiated once per process and **reset** between subjects (not extracted again):
:func:`liver_instance` keeps it. :func:`run_liver` sets the subject's resistances, the liver
compliance and masses of a named parameter set, the initial lobe pressures ``P_t,i(0) = P_t``
(the 80 % rule's estimate), then steps it over cycles of ``P_a(t)`` (from Algorithm 2, held
constant over each communication step at the step's midpoint value; the FMU's integrator is
exact for inputs held constant) with constant ``P_pv`` and ``P_v``, until the cycle means of
``Q_a``, ``Q_pv`` and ``Q_v`` change by less than ``tolerance`` (relative to ``Q_v``) from one
cycle to the next and the volume balance ``Q_v - Q_a - Q_pv`` of the cycle is below the same
tolerance (ERRATA item 8), and returns the last cycle's means.
"""
from __future__ import annotations

import atexit
from dataclasses import dataclass

import numpy as np

from cosim.core import resources
from cosim.fmi.instance import FMUInstance
from cosim.lumped import parameter_sets

_INSTANCE = {}


def fmu_path():
    """The shipped FMI 2.0 liver FMU (:func:`cosim.core.resources.fmu_file`)."""
    return resources.fmu_file("Cosim.Organs.Liver")


def liver_instance():
    """The process's liver FMU instance (created on first use, reset for each run)."""
    inst = _INSTANCE.get("liver")
    if inst is None:
        inst = FMUInstance(fmu_path(), instance_name="liver")
        _INSTANCE["liver"] = inst
        _INSTANCE["resets"] = 0
        atexit.register(inst.close)
    return inst


@dataclass
class LiverRun:
    Q_a: float
    Q_pv: float
    Q_v: float
    cycles: int
    change: float
    t: np.ndarray
    Q_a_t: np.ndarray
    Q_v_t: np.ndarray
    P_t_t: np.ndarray


def liver_parameters(R_ha: float, R_pv: float, R_l: float, P_t: float, set_name: str) -> dict:
    """The FMU parameters: a named set's compliance and masses, the subject's resistances."""
    base = dict(parameter_sets.get(set_name).parameters)
    base.update(R_ha=R_ha, R_pv=R_pv, R_l=R_l, P_t_1_0=P_t, P_t_2_0=P_t, P_t_3_0=P_t)
    return base


def run_liver(t: np.ndarray, P_a: np.ndarray, P_pv: float, P_v: float, parameters: dict, *,
              tolerance: float = 1e-6, max_cycles: int = 50) -> LiverRun:
    """The liver's periodic cycle under the periodic ``P_a`` sampled at ``t`` (0 .. T, closed).

    The circuit is linear with one time constant ``C_l M R_eq`` per lobe, 0.04 s with the
    physiological compliance but about 100 s with the paper's (ERRATA item 13), so the periodic
    state is found by shooting: the map from the lobe pressures at the start of a cycle to
    those at its end is affine and diagonal (the lobes are independent), so two trial cycles
    give its fixed point; the run then starts there and continues until the criterion of the
    module docstring holds (one or two cycles).
    """
    period = float(t[-1] - t[0])
    n = len(t) - 1
    h = period / n
    mid = np.interp(t[:-1] + 0.5 * h, t, P_a)
    inst = liver_instance()
    lobes = ("P_t_1", "P_t_2", "P_t_3")
    names = ("Q_a", "Q_pv", "Q_v") + lobes

    def start(p0):
        inst.reset(dict(parameters, **dict(zip((f"{k}_0" for k in lobes), p0))),
                   {"P_a": float(mid[0]), "P_pv": P_pv, "P_v": P_v})
        _INSTANCE["resets"] += 1
        return inst.stepper(("P_a",), names)

    def one_cycle(step, out, t0):
        out[0] = step.outputs()
        for k in range(n):
            out[k + 1] = step((float(mid[k]),), t0 + k * h, h)

    out = np.empty((n + 1, len(names)))
    xa = np.array([parameters[f"{k}_0"] for k in lobes], dtype=float)
    one_cycle(start(xa), out, 0.0)
    fa = out[-1, 3:].copy()
    xb = xa + 100.0
    one_cycle(start(xb), out, 0.0)
    phi = (out[-1, 3:] - fa) / 100.0
    x_star = np.where(phi < 1 - 1e-12, (fa - phi * xa) / (1 - phi), fa)
    step = start(x_star)
    prev, change = None, np.inf
    for cycle in range(1, max_cycles + 1):
        one_cycle(step, out, (cycle - 1) * period)
        means = np.trapezoid(out[:, :3], dx=h, axis=0) / period
        # periodic: the cycle means repeat and the lobes' volume returns (Q_v = Q_a + Q_pv)
        balance = abs(means[2] - means[0] - means[1]) / abs(means[2])
        change = balance if prev is None else max(balance,
                                                  float(np.max(np.abs(means - prev))) / abs(means[2]))
        if change <= tolerance:
            break
        prev = means
    return LiverRun(float(means[0]), float(means[1]), float(means[2]), cycle, change,
                    np.array(t), out[:, 0].copy(), out[:, 2].copy(), out[:, 3].copy())
