"""Algorithm 3's liver circuit: the shipped liver FMU driven by the hepatic-artery pressure.

The FMU (``fmus/fmi2/Cosim_Organs_Liver.fmu``, three lobes, ``docs/organ-models.md``) is
instantiated once per process and **reset** between subjects (not extracted again):
:func:`liver_instance` keeps it. :func:`run_liver` sets the subject's resistances, the liver
compliance and masses of a named parameter set, the initial lobe pressures ``P_t,i(0) = P_t``
(the 80 % rule's estimate), then steps it over cycles of ``P_a(t)`` (from Algorithm 2, held
constant over each communication step at the step's midpoint value; the FMU's integrator is
exact for inputs held constant) with constant ``P_pv`` and ``P_v``, until the cycle means of
``Q_a``, ``Q_pv`` and ``Q_v`` change by less than ``tolerance`` (relative to ``Q_v``) from one
cycle to the next (ERRATA item 8), and returns the last cycle's means.
"""
from __future__ import annotations

import atexit
from dataclasses import dataclass

import numpy as np

from cosim.lumped import parameter_sets

_INSTANCE = {}


def fmu_path():
    from cosim.lumped.build import repo_root
    return repo_root() / "fmus" / "fmi2" / "Cosim_Organs_Liver.fmu"


def liver_instance():
    """The process's liver FMU instance (created on first use, reset for each run)."""
    inst = _INSTANCE.get("liver")
    if inst is None:
        from cosim.lumped.runner import FMUInstance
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
              tolerance: float = 1e-6, max_cycles: int = 2000) -> LiverRun:
    """Cycles of the liver under the periodic ``P_a`` sampled at ``t`` (0 .. T, closed)."""
    period = float(t[-1] - t[0])
    n = len(t) - 1
    h = period / n
    mid = np.interp(t[:-1] + 0.5 * h, t, P_a)
    inst = liver_instance()
    inst.reset(parameters, {"P_a": float(mid[0]), "P_pv": P_pv, "P_v": P_v})
    _INSTANCE["resets"] += 1
    fmu = inst.raw
    vr_in = [inst.vr["P_a"]]
    vr_out = [inst.vr[k] for k in ("Q_a", "Q_pv", "Q_v", "P_t_1")]
    out = np.empty((n + 1, 4))
    prev = None
    change = np.inf
    time = 0.0
    for cycle in range(1, max_cycles + 1):
        out[0] = fmu.getReal(vr_out)
        for k in range(n):
            fmu.setReal(vr_in, [float(mid[k])])
            fmu.doStep(time, h)
            time = (cycle - 1) * period + (k + 1) * h
            out[k + 1] = fmu.getReal(vr_out)
        means = np.trapezoid(out[:, :3], dx=h, axis=0) / period
        if prev is not None:
            change = float(np.max(np.abs(means - prev)) / abs(means[2]))
            if change <= tolerance:
                break
        prev = means
    return LiverRun(float(means[0]), float(means[1]), float(means[2]), cycle, change,
                    np.array(t), out[:, 0].copy(), out[:, 2].copy(), out[:, 3].copy())
