"""The physiological chain's fit of one subject: stiffness, resistances, compliance.

Data fitted: the cuff pressures ``SBP``, ``DBP`` (simulated at the right brachial site), the
brachial -> radial transit times ``PTT_dc``, ``PTT_hg`` (when given) and the regional flows
(:mod:`.flows`, which include the hepatic-artery flow from its Doppler mean velocity and the
portal flow). Parameters: the stiffness factor ``s``, one total resistance per outlet, the
total compliance ``C_T`` and the cardiac output (the sum of the regional flows). Fixed
(population values, :mod:`.identifiability` says why): ``k_ha``, ``R_l``, ``R_pv``, ``P_v``.

Iteration (each step one periodic run of the same solver, continued from the previous state):

* pressure level: ``R_i <- (Pbar_i + dP - P_out,i) / Q_i`` with ``Pbar_i`` the simulated mean
  pressure at outlet ``i`` and ``dP`` the misfit of the cuff mid-pressure ``(SBP + DBP)/2``;
  every outlet then carries its target flow and the state is shifted by ``dP``;
* stiffness and compliance together: a Broyden (secant) step on ``(ln s, ln C_T)`` for the
  residuals ``(ln PTT_sim/PTT_meas, ln PP_sim/PP_meas)`` (the transit time the mean of both
  arms, PP = SBP - DBP), starting from the scaling Jacobian ``diag(-1/2, -1/2)`` (transit
  time ``~ 1/sqrt(s)``; pulse pressure roughly ``~ 1/sqrt(C)``): both move the pulse pressure
  and the transit time, so they are solved for jointly; each step bounded to a factor 2,
  ``s`` to 0.25-6 and ``C_T`` to ``[0.01, 20] x`` the population value. With ``C_T`` fixed
  (what :mod:`.identifiability` finds for the readings of the cohort format) and
  ``stiffness_weights`` given, ``s`` alone meets the combined condition of the transit time
  and the pulse pressure (:func:`fit_subject`).

until the misfits are below 0.25 mmHg (mid-pressure and pulse pressure), 0.1 ms and 0.5 % of
every outlet's flow, or
``MAX_ITER`` steps, or the compliance sits at a bound (then flagged: with one stiffness
factor fixed by the arm's transit time, the pulse pressure of a subject whose readings are not
mutually consistent may be out of reach). Without transit times ``s`` stays at 1 (population) and is
reported as fixed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from cosim.core.errors import CosimError

from . import anatomy, flows as flowmod, measure
from .parameters import (Parameters, apply, build, initial_resistances, population_compliance,
                         radii_of)

MMHG = 133.322387415
MAX_ITER = 16
TOL_P = 0.25 * MMHG
TOL_PTT = 1e-4
TOL_Q = 5e-3
RUN_TOL = 2e-3
LOOSE_TOL = 1e-2
NEAR_P, NEAR_PTT = 2 * MMHG, 5e-4


class CalibrationError(CosimError):
    """The fit could not be completed (the message says why)."""


@dataclass
class Fit:
    params: Parameters
    model: object
    cycle: object
    sim: dict                  # measurements of the final cycle (measure.measurements)
    iterations: int
    converged: bool
    notes: list
    s_fixed: bool
    history: list


def targets(subject) -> dict:
    return {"SBP": subject["SBP"], "DBP": subject["DBP"],
            **{k: subject.get(k) for k in anatomy.PTT_PATHS}}


def _ptt(meas: dict, tg: dict) -> tuple[float | None, float | None]:
    keys = [k for k in anatomy.PTT_PATHS if tg.get(k) is not None]
    if not keys:
        return None, None
    return (float(np.mean([meas[k] for k in keys])), float(np.mean([tg[k] for k in keys])))


def outlet_pressures(cyc) -> dict:
    return {n: cyc.mean(f"{v}@end", "P") for n, (v, _) in anatomy.OUTLETS.items()}


def fit_subject(subject, *, model=None, start: Parameters | None = None,
                fixed: frozenset = frozenset(), stiffness_weights=None) -> Fit:
    """Calibrate ``subject`` (cohort readings, SI); see the module docstring. ``fixed``: of
    ``{"s", "C_T"}``, those held at their population values (1, and ``tau / R_T`` with
    ``tau = 1.4 s``), e.g. because the readings cannot identify them. ``stiffness_weights``
    ``(w_T, w_PP)`` (with ``C_T`` fixed): ``s`` meets the combined condition
    ``w_T (T_sim - T) + w_PP (PP_sim - PP) = 0`` instead of the transit time alone
    (:func:`.identifiability.stiffness_weights`, normalised to unit slope in ``ln s``)."""
    if subject.get("SBP") is None or subject.get("DBP") is None:
        raise CalibrationError(f"subject {subject.id!r}: the physiological chain needs the cuff "
                               "pressures SBP and DBP")
    notes = []
    Q, fnotes = flowmod.regional_flows(subject)
    notes += fnotes
    tg = targets(subject)
    radii = radii_of(subject)
    CO = sum(Q.values())
    mid_t, pp_t = 0.5 * (tg["SBP"] + tg["DBP"]), tg["SBP"] - tg["DBP"]
    MAP = tg["DBP"] + pp_t / 3.0
    if start is None:
        p0 = Parameters(1.0, {}, 1.0, CO, Q)
        p = replace(p0, R=initial_resistances(MAP, Q, p0.P_t),
                    C_T=population_compliance(MAP, CO))
    else:
        p = start                     # e.g. the previous fit's estimate (a refit)
    s_fixed = _ptt({k: 0.0 for k in anatomy.PTT_PATHS}, tg)[1] is None or "s" in fixed
    if s_fixed and "s" not in fixed:
        notes.append("no transit time (PTT_dc, PTT_hg): stiffness factor fixed at 1 "
                     "(population wave speeds)")
    C_pop = population_compliance(MAP, CO)
    if model is None:
        model = build(radii, subject.period, p)
    else:
        apply(model, p)
    history, prev = [], None
    converged = False
    J0 = np.array([[-0.5, 0.0], [0.0, -0.5]])      # d(ln PTT, ln PP) / d(ln s, ln C_T)
    Jb = J0.copy()
    cyc = meas = None
    near = False
    for it in range(1, MAX_ITER + 1):
        tol = RUN_TOL if near or it > 2 else LOOSE_TOL
        try:
            cyc = model.run(tolerance=tol)
        except CosimError:
            try:                      # once more from a fresh solver (mean-flow state), longer
                model = build(radii, subject.period, p)
                cyc = model.run(tolerance=tol, max_cycles=80)
            except CosimError as err:
                raise CalibrationError(f"subject {subject.id!r}: iteration {it}: {err}") from None
        meas = measure.measurements(cyc, radii)
        mid_s, pp_s = 0.5 * (meas["SBP"] + meas["DBP"]), meas["SBP"] - meas["DBP"]
        ptt_s, ptt_m = _ptt(meas, tg)
        if ptt_s is not None and not ptt_s > 0:
            raise CalibrationError(f"subject {subject.id!r}: iteration {it}: the simulated "
                                   f"brachial -> radial transit time is {1e3 * ptt_s:.3g} ms "
                                   "(the pulse feet could not be told apart)")
        dP, dPP = mid_t - mid_s, pp_t - pp_s
        dT = 0.0 if ptt_m is None else ptt_s - ptt_m
        r_s = None if ptt_m is None else math.log(ptt_s / ptt_m)
        if stiffness_weights is not None and ptt_m is not None:
            # the combined condition, in the transit time's units and sign (slope -1/2 in ln s)
            r_s = -0.5 * (stiffness_weights[0] * (ptt_s - ptt_m) + stiffness_weights[1] * -dPP)
            dT = r_s * ptt_m
        history.append({"s": p.s, "C_T": p.C_T, "R_T": p.R_T, "SBP": meas["SBP"],
                        "DBP": meas["DBP"], "PTT": ptt_s, "cycles": cyc.cycles})
        Pbar = outlet_pressures(cyc)
        dQ = max(abs(cyc.mean(f"{v}@end", "Q") / Q[n] - 1) for n, (v, _) in anatomy.OUTLETS.items())
        if "C_T" in fixed:
            dPP = 0.0
        if s_fixed:
            dT = 0.0
        if abs(dP) < TOL_P and abs(dPP) < TOL_P and abs(dT) < TOL_PTT and dQ < TOL_Q:
            if near:
                converged = True
                break
        was_near = near
        near = abs(dP) < NEAR_P and abs(dPP) < NEAR_P and abs(dT) < NEAR_PTT
        if near and not was_near and abs(dP) < TOL_P and abs(dPP) < TOL_P and abs(dT) < TOL_PTT \
                and dQ < TOL_Q:
            continue                     # rerun at the tight tolerance before accepting
        if it == MAX_ITER:
            break
        R = {}
        for n in p.R:
            P_out = p.P_t if n == "liver" else model.terminals[n][3]
            R[n] = max(Pbar[n] + dP - P_out, 5 * MMHG) / Q[n]
        # Broyden step on x = (ln s, ln C_T) for r = (ln PTT_sim/PTT, ln PP_sim/PP)
        x = np.array([math.log(p.s), math.log(p.C_T)])
        r = np.array([0.0 if s_fixed else r_s,
                      0.0 if "C_T" in fixed else math.log(pp_s / pp_t)])
        if prev is not None:
            dx, dr = x - prev[0], r - prev[1]
            if dx @ dx > 1e-12:
                Jb = Jb + np.outer(dr - Jb @ dx, dx) / (dx @ dx)
            if r @ r > 2.0 * (prev[1] @ prev[1]) or not (Jb[0, 0] < 0 and Jb[1, 1] < 0):
                Jb = J0.copy()             # a step made things worse: back to the scaling law
        free = [i for i, f in enumerate((s_fixed, "C_T" in fixed)) if not f]
        step = np.zeros(2)
        if free:
            Jf = Jb[np.ix_(free, free)]
            try:
                step[free] = -np.linalg.solve(Jf, r[free])
            except np.linalg.LinAlgError:
                step[free] = -r[free] / np.diag(Jf)
        step = np.clip(step, -math.log(2), math.log(2))
        s_new = float(np.clip(p.s * math.exp(step[0]), 0.25, 6.0))
        C_new = float(np.clip(p.C_T * math.exp(step[1]), 0.01 * C_pop, 20 * C_pop))
        if "C_T" in fixed:
            C_new = C_pop
        at_bound = "C_T" not in fixed and C_new in (0.01 * C_pop, 20 * C_pop) and C_new == p.C_T
        if at_bound and abs(dP) < NEAR_P and abs(dT) < NEAR_PTT:
            break                     # the pulse pressure cannot be reached: flagged below
        prev = (x, r)
        p = replace(p, s=s_new, R=R, C_T=C_new)
        apply(model, p)
        model.shift_pressure(dP)
    if not converged:
        notes.append(f"fit not converged in {MAX_ITER} steps (last misfits: mid-pressure "
                     f"{dP / MMHG:.2g} mmHg, pulse pressure {dPP / MMHG:.2g} mmHg, transit "
                     f"{dT * 1e3:.2g} ms)")
    if "C_T" not in fixed and p.C_T in (0.01 * C_pop, 20 * C_pop):
        notes.append("total compliance at a bound of its range")
    return Fit(p, model, cyc, meas, len(history), converged, notes, s_fixed, history)
