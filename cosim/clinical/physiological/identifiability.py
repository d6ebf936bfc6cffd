"""Which parameters the fitted readings determine, and how well: the covariance of the fit.

The fit (:mod:`.calibrate`) is a square system: each estimated parameter is set so that one
*condition* is met exactly,

=============  ==================================================================  =========
parameter      condition (simulated = measured)                                    reading
=============  ==================================================================  =========
``R_T``        cuff mid-pressure ``m = (SBP + DBP) / 2``                           cuff
``C_T``        cuff pulse pressure ``PP = SBP - DBP``                              cuff
``s``          brachial -> radial transit time, mean of the arms ``T``             PTT
``CO``         cardiac output, the sum of the regional flows                       Doppler
``R_ha``       hepatic-artery flow ``ha.MV x pi ha.D^2 / 4``                       Doppler
=============  ==================================================================  =========

so its estimate is ``theta = h^-1(a)``, ``a`` the measured conditions, ``h`` the model, and to
first order its covariance is the sandwich (delta method)

    Cov(ln theta_E) = H^-1 (S_a + H_phi S_phi H_phi^T) H^-T,     H = dh_E / d ln theta_E,

with ``S_a`` the measured conditions' covariance (:mod:`.noise`: ``var m = sd_P^2 / 2``,
``var PP = 2 sd_P^2``, ``var T`` the transit times' over the arms, ``CO`` and ``Q_ha``
propagated from the flow readings, :func:`.flows.flow_sd`) and ``phi`` everything the fit
holds fixed but does not know exactly: the parameters fixed at their population values (sd of
``ln``: :data:`POPULATION_SD`) and the measured diameters that set the arm arteries'
geometry (``c.D``, ``g.D``: radial and ulnar radii, wave speed, impedance; sd
``noise.SD["D"] / D``; the brachial legs' diameters enter the transit time's variance through
Olufsen's law). The sensitivities ``H``, ``H_phi`` are logarithmic forward differences of
step ``H_STEP``, ``y (ln y(theta e^h) - ln y(theta)) / h`` (exact for a power law; the
conditions are positive), one periodic run per column from the fitted state; a diameter
column is a new solver with the perturbed radii, started from the fitted state.

Identifiability: a parameter is *estimated* only when the readings determine it better than
the population does, ``sd <= POPULATION_SD``; otherwise it is **fixed** at its population
value (its condition dropped, the others' covariance recomputed with it among ``phi``) and
reported as fixed with the standard deviation it would have if estimated. The dropping starts
from the largest ratio ``sd / POPULATION_SD``. ``k_ha``, ``R_l``, ``R_pv`` have no condition
of their own (no reading fits them): always fixed, reported with ``1 / sqrt(F_jj)``,
``F = J^T S_a^-1 J`` (``R_pv``: exactly zero column, the arterial side does not see it; with
the portal flow as the liver's input). The twin experiment (:mod:`.twin`) checks that these
intervals cover the truth.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import anatomy, measure, stiffness
from .flows import flow_sd
from .model import BLOOD
from .noise import SD, sd_of
from .parameters import apply, build

CANDIDATES = ("s", "R_T", "C_T", "CO", "R_ha", "k_ha", "R_l", "R_pv")
CONDITION = {"R_T": "mid", "C_T": "PP", "s": "PTT", "CO": "CO", "R_ha": "Q_ha"}
CONDITIONS = ("mid", "PP", "PTT", "CO", "Q_ha")
POPULATION_SD = {"s": 0.2, "R_T": 0.2, "C_T": 0.25, "CO": 0.2, "R_ha": 0.3, "k_ha": 0.15,
                 "R_l": 0.2, "R_pv": 0.2}
"""Population spread (sd of ``ln``) of each candidate: what is known of a fixed parameter
(healthy-adult ranges, :mod:`.synthetic`), and the bar an estimate must clear."""
GEOMETRY_SITES = ("c", "g")
"""Sites whose measured diameter sets vessels' geometry and is propagated by simulation."""
H_STEP = 0.15
H_DIAMETER = 0.1
RUN_TOL = 2e-3


@dataclass
class Identifiability:
    rows: list              # the conditions
    columns: list           # candidates, then the geometry nuisances ("D:c", ...)
    J: np.ndarray           # (conditions, columns), d condition / d ln column (SI)
    estimated: dict         # name -> sd in ln (sandwich)
    fixed: dict             # name -> sd in ln if it were estimated (inf: no information)
    simulations: int
    S_a: np.ndarray = None  # measured conditions' covariance
    nuisance_sd: dict = None
    stiffness_weights: tuple | None = None   # (PTT, PP) weights of s's condition, or None

    def to_dict(self) -> dict:
        return {"rows": self.rows, "columns": self.columns, "J": self.J.tolist(),
                "stiffness_condition_weights": self.stiffness_weights,
                "estimated_sd_ln": self.estimated,
                "fixed_sd_ln_if_estimated": {k: (None if not math.isfinite(v) else v)
                                             for k, v in self.fixed.items()}}


def conditions(meas: dict, cyc, p, ptt_keys) -> dict:
    """The conditions' simulated values (SI); ``PTT`` only with transit times."""
    out = {"mid": 0.5 * (meas["SBP"] + meas["DBP"]), "PP": meas["SBP"] - meas["DBP"]}
    if ptt_keys:
        out["PTT"] = float(np.mean([meas[k] for k in ptt_keys]))
    out["CO"] = p.CO
    out["Q_ha"] = cyc.mean("hepatic_artery@end", "Q")
    return out


def transit_time_sd(k: str, subject, radii, s: float) -> float:
    """sd [s] of one transit-time reading: the reading's own (:mod:`.noise`) and the brachial
    leg's measured diameter through Olufsen's law (errors in variables: a radius error
    ``sd_D / D`` moves the wave speed by ``d ln c / d ln r``; the radial leg's diameter is a
    simulated nuisance, :data:`GEOMETRY_SITES`)."""
    b, r = anatomy.PTT_PATHS[k]
    legs = []
    for site in (b, r):
        vessel = anatomy.SITES[site][0]
        seg = next(g for g in anatomy.SEGMENTS if g.name == vessel)
        legs.append((site, vessel, seg.length, stiffness.wave_speed(radii[vessel], s, BLOOD.rho)))
    T = sum(L / c for _, _, L, c in legs)
    v2 = SD["PTT"] ** 2
    for site, vessel, L, c in legs:
        if site in GEOMETRY_SITES:
            continue
        r0 = radii[vessel]
        eh = stiffness.eh_over_r(r0)
        dlnc = 0.5 * stiffness.K2 * r0 * (eh - stiffness.K3) / eh
        v2 += (L / c / T * dlnc * SD["D"] / (2 * r0) * subject[k]) ** 2
    return math.sqrt(v2)


def measured_covariance(subject, ptt_keys, radii, s: float) -> np.ndarray:
    """``S_a``: covariance of the measured conditions (order :data:`CONDITIONS`), SI."""
    S = np.zeros((len(CONDITIONS), len(CONDITIONS)))
    i = {c: n for n, c in enumerate(CONDITIONS)}
    S[i["mid"], i["mid"]] = SD["SBP"] ** 2 / 2
    S[i["PP"], i["PP"]] = 2 * SD["SBP"] ** 2
    if ptt_keys:
        S[i["PTT"], i["PTT"]] = sum(transit_time_sd(k, subject, radii, s) ** 2
                                    for k in ptt_keys) / len(ptt_keys) ** 2
    f = flow_sd(subject, sd_of)
    S[i["CO"], i["CO"]], S[i["Q_ha"], i["Q_ha"]] = f["CO"] ** 2, f["Q_ha"] ** 2
    S[i["CO"], i["Q_ha"]] = S[i["Q_ha"], i["CO"]] = f["cov"]
    return S


def _geometry_radii(radii: dict, site: str, f: float) -> dict:
    out = dict(radii)
    for g in anatomy.SEGMENTS:
        if g.site == site:
            out[g.name] = radii[g.name] * f
    return out


def sensitivities(fit, ptt_keys) -> tuple[list, np.ndarray, int]:
    """``J`` (conditions x columns) at the fit: candidates by in-place runs from the fitted
    state (restored after each), geometry nuisances by a solver with perturbed radii."""
    model, p0 = fit.model, fit.params
    base = conditions(fit.sim, fit.cycle, p0, ptt_keys)
    columns = list(CANDIDATES) + [f"D:{s}" for s in GEOMETRY_SITES]
    J = np.zeros((len(CONDITIONS), len(columns)))
    snap = model.solver.snapshot()
    sims = 0

    def column(j, cyc, radii, p, h):
        m = measure.measurements(cyc, radii)
        y = conditions(m, cyc, p, ptt_keys)
        # the logarithmic difference, exact for a condition that is a power of the
        # parameter (the cardiac output's own, the transit time's ~ s^-1/2), where the plain
        # forward difference of step 0.15 is off by up to (e^h - 1) / h = 1.08
        J[:, j] = [base[c] * math.log(y[c] / base[c]) / h if c in base else 0.0
                   for c in CONDITIONS]

    for j, name in enumerate(CANDIDATES):
        p = p0.scaled(name, math.exp(H_STEP))
        before = dict(model.terminals)
        apply(model, p)
        if name not in ("CO", "s") and model.terminals == before:
            continue                                   # no effect on the arterial side
        if name in ("R_T", "CO"):
            model.shift_pressure((math.exp(H_STEP) - 1) * base["mid"])
        cyc = model.run(tolerance=RUN_TOL)
        sims += 1
        column(j, cyc, model.radii, p, H_STEP)
        apply(model, p0)
        model.solver.restore(snap)
    for k, site in enumerate(GEOMETRY_SITES):
        radii = _geometry_radii(model.radii, site, math.exp(H_DIAMETER))
        other = build(radii, model.period, p0)
        other.take_state(model)
        cyc = other.run(tolerance=RUN_TOL, max_cycles=60)
        sims += 1
        column(len(CANDIDATES) + k, cyc, radii, p0, H_DIAMETER)
    return columns, J, sims


def _selector(free, weights) -> np.ndarray:
    """Each free parameter's condition as a row over :data:`CONDITIONS`; ``s``'s is the
    combination ``weights = (w_PTT, w_PP)`` when given, else the transit time."""
    C = np.zeros((len(free), len(CONDITIONS)))
    for n, f in enumerate(free):
        if f == "s" and weights is not None:
            C[n, CONDITIONS.index("PTT")], C[n, CONDITIONS.index("PP")] = weights
        else:
            C[n, CONDITIONS.index(CONDITION[f])] = 1.0
    return C


def covariance(J, S_a, columns, free, nuisance_sd, weights=None) -> np.ndarray:
    """The sandwich covariance of ``ln theta`` for the exact fit of ``free`` (module
    docstring); ``nuisance_sd``: column -> sd of ``ln`` of everything else; ``weights``: the
    stiffness condition's (:func:`stiffness_weights`)."""
    C = _selector(free, weights)
    cols = [columns.index(f) for f in free]
    others = [n for n, c in enumerate(columns) if c not in free]
    H = C @ J[:, cols]
    Hp = C @ J[:, others]
    Sp = np.diag([nuisance_sd[columns[n]] ** 2 for n in others])
    S = C @ S_a @ C.T + Hp @ Sp @ Hp.T
    G = np.linalg.inv(H)
    return G @ S @ G.T


def stiffness_weights(ident: "Identifiability") -> tuple[float, float]:
    """The best linear combination of the transit-time and pulse-pressure conditions for
    ``s`` with ``C_T`` fixed: both see the stiffness (the transit time through the arm's wave
    speed, the pulse pressure through the aorta's characteristic impedance ``rho c / A``) and
    both see the unknowns (the compliance, the diameters, the cardiac output), so the weights
    are those of the generalised least-squares estimate of ``s`` from the pair,
    ``w = S2^-1 h_s`` with ``h_s = d(T, PP) / d ln s`` and ``S2`` the pair's covariance: the
    readings' and every other column's (the estimated ones with their sd from the transit-time
    fit), normalised so that ``w . h_s = 1``."""
    cols = ident.columns
    i = [CONDITIONS.index("PTT"), CONDITIONS.index("PP")]
    js = cols.index("s")
    h = ident.J[i, js]
    others = [n for n, c in enumerate(cols) if c != "s"]
    sd = {**ident.nuisance_sd, **ident.estimated}
    Hp = ident.J[np.ix_(i, others)]
    S2 = ident.S_a[np.ix_(i, i)] + Hp @ np.diag([sd[cols[n]] ** 2 for n in others]) @ Hp.T
    w = np.linalg.solve(S2, h)
    w = w / float(w @ h)
    return float(w[0]), float(w[1])


def with_stiffness_weights(ident: "Identifiability", weights) -> "Identifiability":
    """The covariance again for the refit whose ``s`` meets the combined condition."""
    free = list(ident.estimated)
    cov = covariance(ident.J, ident.S_a, ident.columns, free, ident.nuisance_sd, weights)
    est = {f: float(math.sqrt(max(cov[n, n], 0.0))) for n, f in enumerate(free)}
    return Identifiability(ident.rows, ident.columns, ident.J, est, ident.fixed,
                           ident.simulations, ident.S_a, ident.nuisance_sd, tuple(weights))


def analyse(fit, subject) -> Identifiability:
    model, p0 = fit.model, fit.params
    ptt_keys = [k for k in anatomy.PTT_PATHS if subject.get(k) is not None]
    columns, J, sims = sensitivities(fit, ptt_keys)
    S_a = measured_covariance(subject, ptt_keys, model.radii, p0.s)
    nsd = dict(POPULATION_SD)
    for site in GEOMETRY_SITES:
        D = subject.get(f"{site}.D")
        nsd[f"D:{site}"] = SD["D"] / D if D else 0.0
    free = [c for c in CONDITION if c != "s" or ptt_keys]
    est = {}
    while free:
        try:
            cov = covariance(J, S_a, columns, free, nsd)
            sds = np.sqrt(np.clip(np.diag(cov), 0, None))
            ok = bool(np.all(np.isfinite(sds)))
        except np.linalg.LinAlgError:
            ok = False
        if not ok:          # singular: drop the parameter whose condition sees it least
            ci = {c: n for n, c in enumerate(CONDITIONS)}
            k = min(free, key=lambda f: abs(J[ci[CONDITION[f]], columns.index(f)]) /
                    math.sqrt(S_a[ci[CONDITION[f]], ci[CONDITION[f]]] or 1.0))
            free.remove(k)
            continue
        ratio = {f: sds[n] / POPULATION_SD[f] for n, f in enumerate(free)}
        worst = max(ratio, key=ratio.get)
        if ratio[worst] <= 1.0:
            est = {f: float(sds[n]) for n, f in enumerate(free)}
            break
        free.remove(worst)
    fixed = {}
    d = np.sqrt(np.clip(np.diag(S_a), 1e-300, None))
    for name in CANDIDATES:
        if name in est:
            continue
        sd = math.inf
        if name in CONDITION and (name != "s" or ptt_keys):
            try:
                cov = covariance(J, S_a, columns, list(est) + [name], nsd)
                sd = float(math.sqrt(max(cov[-1, -1], 0.0)))
            except np.linalg.LinAlgError:
                pass
        else:
            Fjj = float(np.sum((J[:, columns.index(name)] / d) ** 2))
            sd = 1 / math.sqrt(Fjj) if Fjj > 0 else math.inf
        fixed[name] = sd
    return Identifiability(list(CONDITIONS), columns, J, est, fixed, sims, S_a, nsd)
