"""The physiological chain for one subject: fit, identifiability, liver, guard, held-out.

:func:`calibrate_subject` is a plain picklable function (process pools, Dask) returning a
JSON-serialisable record (SI), or raising :class:`~cosim.core.errors.CosimError`:

1. fit (:mod:`.calibrate`) of ``s``, the outlet resistances and ``CO`` to the cuff
   mid-pressure, the transit times and the regional flows, ``C_T`` at its population value;
2. identifiability (:mod:`.identifiability`): the estimated set with standard deviations
   (the fit's sandwich covariance), the fixed parameters with the standard deviation they
   would have; a parameter of the fit that turns out identifiable (``C_T``: then fitted to the
   cuff pulse pressure) or not (``s``: then fixed at 1) is refitted;
3. the liver FMU under the simulated intrahepatic arterial pressure (:mod:`.liver`);
4. plausibility (:mod:`.guard`): status ``ok`` or ``flagged`` with the reasons;
5. simulated against measured at every site, and the held-out predictions (:mod:`.validate`).
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from cosim.core.errors import CosimError

from . import calibrate, guard, identifiability, liver, model as modelmod, validate
from .stiffness import eh_over_r

FITTED = ("SBP", "DBP", "PTT_dc", "PTT_hg") + tuple(f"{s}.Q" for s in "odhcgef") + ("ha.MV",)
COMPARED = FITTED + tuple(f"{s}.{q}" for s in "odhcgef" for q in ("PS", "ED", "VTI")) + (
    "ha.PS", "ha.RI", "e.PP", "pv.MV")


def _portal_velocity(subject, p) -> float | None:
    D = subject.get("pv.D")
    return None if D is None else p.flows["gut"] / (math.pi * D * D / 4)


def _waveforms(cyc, keep=("site:d", "site:c", "site:ha", "site:o", "site:root")) -> dict:
    k = max(1, len(cyc.t) // 150)
    out = {"t": cyc.t[::k].tolist()}
    for name in keep:
        for q in ("P", "Q", "u"):
            out[f"{name}.{q}"] = cyc.data[name][q][::k].tolist()
    return out


def calibrate_subject(subject, cfg=None) -> dict:
    t0 = time.perf_counter()
    runs0 = modelmod.COUNTER["runs"]
    # identifiability first: fit with the compliance at its population value, then ask the
    # sensitivities which of the parameters the readings determine (identifiability.py)
    fit = calibrate.fit_subject(subject, fixed=frozenset({"C_T"}))
    ident = identifiability.analyse(fit, subject)
    fixed = frozenset(k for k in ("s", "C_T") if k not in ident.estimated)
    if fixed != frozenset({"C_T"}) and not (fit.s_fixed and fixed == {"s", "C_T"}):
        start = fit.params
        if "s" in fixed:
            start = replace(start, s=1.0)
        fit = calibrate.fit_subject(subject, model=fit.model, fixed=fixed, start=start)
        fit.notes.append("refit with " + (", ".join(sorted(fixed)) or "nothing") +
                         " fixed (the identifiability analysis at the first fit)")
    elif "s" in ident.estimated and not fit.s_fixed:
        # s from the transit time and the pulse pressure together (the compliance is fixed,
        # so the pulse pressure is free to tell the aorta's stiffness)
        w = identifiability.stiffness_weights(ident)
        fit = calibrate.fit_subject(subject, model=fit.model, fixed=fixed, start=fit.params,
                                    stiffness_weights=w)
        ident = identifiability.with_stiffness_weights(ident, w)
    refix = fixed
    p, cyc = fit.params, fit.cycle
    meas = dict(fit.sim)
    pv = _portal_velocity(subject, p)
    if pv is not None:
        meas["pv.MV"] = pv
    # the liver FMU under the intrahepatic arterial pressure P_C = P - R_p Q at the HA's end
    R_p, R_d = fit.model.terminals["liver"][:2]
    end = cyc.data["hepatic_artery@end"]
    P_C = end["P"] - R_p * end["Q"]
    Q_a = cyc.mean("hepatic_artery@end", "Q")
    try:
        check = liver.check_with_fmu(cyc.t, P_C, R_d, p.flows["gut"], Q_a, p.liver,
                                     liver_set=getattr(cfg, "liver_set", "LiverPhysiological"))
    except (CosimError, OSError) as err:  # the FMU is optional for the calibration itself
        fmu = {"model": liver.LIVER_MODEL, "error": f"{type(err).__name__}: {err}"}
        fQ_a = None
    else:
        fQ_a = check.Q_a
        fmu = {"model": liver.LIVER_MODEL, "Q_a": check.Q_a, "Q_pv": check.Q_pv,
               "Q_v": check.Q_v, "balance": abs(check.Q_v - check.Q_a - check.Q_pv) / check.Q_v,
               "setting": check.setting}
    flags = guard.check(fit, meas, subject, fQ_a)
    if not fit.converged:
        flags.append("fit not converged (see notes)")
    held = validate.held_out(subject, meas)
    sites = {}
    for k in COMPARED:
        m = subject.get(k)
        if m is not None and k in meas:
            sites[k] = {"measured": m, "simulated": meas[k], "fitted": k in FITTED}
    values = p.summary()
    params = {}
    for name in identifiability.CANDIDATES:
        v = values[name]
        if name in ident.estimated and not (name == "s" and fit.s_fixed) \
                and not (name == "C_T" and "C_T" in refix):
            params[name] = {"value": v, "sd_ln": ident.estimated[name], "status": "estimated"}
        else:
            sd = ident.fixed.get(name, ident.estimated.get(name))
            params[name] = {"value": v, "status": "fixed",
                            "sd_ln_if_estimated": sd if sd is not None and math.isfinite(sd)
                            else None}
    Q_pv = p.flows["gut"]
    lowest = min(float(d["P"].min()) for d in cyc.data.values())
    highest = max(float(d["P"].max()) for d in cyc.data.values())
    rec = {
        "subject": subject.id, "chain": "physiological",
        "status": "flagged" if flags else "ok", "flags": flags, "notes": fit.notes,
        "parameters": params,
        "resistances": dict(p.R), "flows": dict(p.flows),
        "liver": {"Q_a": Q_a, "Q_pv": Q_pv, "total": Q_a + Q_pv,
                  "P_t": p.P_t, "P_pv": p.liver.portal_pressure(Q_a, Q_pv),
                  "Q_a_min": float(cyc.data["site:ha"]["Q"].min()), "RI": meas["ha.RI"],
                  "fmu": fmu},
        "pressure_range": [lowest, highest],
        "wave_speed": {v: float(np.sqrt(2 / 3 * p.s * (calibrate_eh(fit.model.radii[v]))
                                        / modelmod.BLOOD.rho))
                       for v in ("ascending_aorta", "descending_aorta", "r_brachial",
                                 "r_radial", "hepatic_artery")},
        "sites": sites, "held_out": held,
        "held_out_median_abs_error": validate.median_abs_error(held),
        "identifiability": ident.to_dict(),
        "iterations": fit.iterations, "converged": fit.converged,
        "simulations": modelmod.COUNTER["runs"] - runs0,
        "cycles": int(sum(h["cycles"] for h in fit.history)),
        "waveforms": _waveforms(cyc),
        "calibration_wall_s": time.perf_counter() - t0,
    }
    return rec


def calibrate_eh(r0: float) -> float:
    return eh_over_r(r0)


__all__ = ["calibrate_subject"]
