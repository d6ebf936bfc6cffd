"""The paper's Algorithms 1-3 (section "Numerical Study"), with the reading notes applied.

Algorithm 1 (``alg:blood``), for each arm segment ``h -> g`` (left) and ``d -> c`` (right):
the brachial artery (length ``l = 10 cm``, measured area at the proximal site) splits into two
identical branches, radial and ulnar (measured radial area). One condition per end (ERRATA
item 7): the measured Doppler velocity at the proximal site (:mod:`.waveforms`), and at both
distal ends an RCR with ``R_tot0 = (MAP - P_venous) / Q_radial`` (cuff MAP, measured radial
flow), ``R_p = 0.1 R_tot0``, ``R_d = 0.9 R_tot0`` and a fixed compliance. One ``beta`` per
subject for all vessels (the paper's single elasticity). The paper's criterion
``DIFF_beta = |Q - mean Q(l_2/2)|`` (measured radial flow against the simulated radial flow at
mid-length, averaged over a periodic cycle, ERRATA item 8) is scanned over the paper's range
(log grid) and its argmin taken; ``beta`` is the mean of the two segments. Then, with that
``beta``, each segment is simulated again and ``R_tot = P / Q`` with ``P`` the cycle mean of
the pressure at the distal end (``eq:alg_P_update``) and ``Q`` the measured radial flow;
``R_tot`` is the mean over both segments, ``R_p = 0.1 R_tot``, ``R_d = 0.9 R_tot``.

Note on identifiability (ERRATA item 17): with a velocity-prescribed inlet the inflow is
``Q = A(p) u`` and the area breathes with the pressure, so the mean flow depends on ``beta``
weakly, through the distension at the inlet only; :class:`BetaScan` reports the relative spread
of ``DIFF`` over the scan so the weakness is visible. :mod:`.estimator` gives an identifiable
estimate.

Algorithm 2 (``alg:liver``): abdominal aorta A (measured area at ``o``, 5 cm) -> hepatic
artery (5 cm, area: mean of the two brachial areas, ERRATA item 14) + abdominal aorta B (5 cm,
half of A's area, absorbing end), the measured Doppler velocity at ``o``, the RCR of
Algorithm 1 with the paper's ``C = 4e-5 cm^5/dyn`` at the hepatic artery's end. ``P_a`` and
``Q_a`` are the cycle means at the hepatic artery's end (where the liver attaches), then
``Q_pv = 3 Q_a``, ``Q_v = Q_a + Q_pv``, ``P_t = P_pv - 0.8 (P_pv - P_v)`` and
``R_ha = (P_a - P_t)/Q_a``, ``R_pv = (P_pv - P_t)/Q_pv``, ``R_l = (P_t - P_v)/Q_v``
(``eq:liver_resistance``). ``P_pv <= P_v`` is rejected (ERRATA item 12).

Algorithm 3 (``alg:inferiorVC``): the liver FMU with those resistances under ``P_a(t)``
(:mod:`.liver`) to its periodic state; ``Q_n = Q_o - Q_a - Q_pv + Q_v`` (inferior vena cava),
venous return ``Q_d + Q_e + Q_f + Q_h + Q_n`` against cardiac output
``Q_d + Q_e + Q_f + Q_h + Q_o``, relative error ``|VR - CO| / CO`` (ERRATA item 16: equal by
construction up to the liver circuit's departure from ``Q_v = Q_a + Q_pv``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cosim.model.boundary_conditions import RCR, NonReflecting, Velocity
from cosim.core.errors import CosimError, InputError
from cosim.physics.blood import Blood

from .config import Config
from .liver import liver_parameters, run_liver
from .simulate import Layout, Simulation, VesselLayout, simulate_network
from .waveforms import site_waveform

SEGMENTS = (("h", "g"), ("d", "c"))     # (brachial site, radial site): left, right


class EstimationError(CosimError):
    """An estimate cannot be made for a subject (the message says why)."""


def arm_blood(cfg: Config) -> Blood:
    return Blood(cfg.rho_arm, cfg.mu, cfg.profile_order)


def abdomen_blood(cfg: Config) -> Blood:
    return Blood(cfg.rho_abdomen, cfg.mu, cfg.profile_order)


def mean_pressure(subject, cfg: Config) -> float:
    m = subject.mean_pressure
    return cfg.default_MAP if m is None else m


def initial_total_resistance(subject, dist: str, cfg: Config) -> float:
    """``R_tot0 = (MAP - P_venous) / Q_radial`` [Pa s/m^3] of the distal RCRs."""
    return (mean_pressure(subject, cfg) - cfg.P_venous) / subject[f"{dist}.Q"]


def arm_layout(subject, prox: str, dist: str, beta: float, cfg: Config) -> Layout:
    L = cfg.arm_length
    Ab, Ar = subject.area(prox), subject.area(dist)
    return Layout(
        (VesselLayout("brachial", prox, "elbow", L, Ab, beta, cfg.P0),
         VesselLayout("radial", "elbow", dist, L, Ar, beta, cfg.P0),
         VesselLayout("ulnar", "elbow", "ulnar_end", L, Ar, beta, cfg.P0)),
        (("proximal", "brachial", 0.0), ("radial_mid", "radial", 0.5),
         ("distal", "radial", 1.0)))


_CONTINUE: dict = {}


def forget_states() -> None:
    """Drop the states kept for continuation (at the start of each subject: its results then
    do not depend on what the process ran before)."""
    _CONTINUE.clear()


def simulate_arm(subject, prox: str, dist: str, beta: float, R_tot: float,
                 cfg: Config) -> Simulation:
    """One periodic run of the brachial -> radial + ulnar segment; continues from the previous
    run of the same subject and segment (see :func:`.simulate.simulate_network`)."""
    inflow = site_waveform(subject, prox).table(source=f"{subject.id} site {prox}")
    rcr = dict(R_p=cfg.R_p_fraction * R_tot, R_d=(1 - cfg.R_p_fraction) * R_tot, C=cfg.C_arm,
               P_out=cfg.P_venous)
    conditions = {prox: Velocity(inflow), dist: RCR(**rcr), "ulnar_end": RCR(**rcr)}
    key = (subject.id, prox, dist)
    args = (arm_layout(subject, prox, dist, beta, cfg), conditions, arm_blood(cfg),
            subject.period)
    kw = dict(dx=cfg.dx, order=cfg.order, tolerance=cfg.tolerance, max_cycles=cfg.max_cycles,
              sample_interval=cfg.sample_interval)
    try:
        sim = simulate_network(*args, **kw, start=_CONTINUE.get(key))
    except CosimError:
        if key not in _CONTINUE:
            raise
        sim = simulate_network(*args, **kw)      # retry from the mean-flow state
    _CONTINUE[key] = sim.final
    return sim


# -- Algorithm 1 ---------------------------------------------------------------------------
@dataclass
class BetaScan:
    """The paper's scan of ``DIFF_beta`` over its range for one segment."""

    segment: str
    grid: list
    diff: list                  # [m^3/s]; NaN where the run failed
    failures: dict              # beta -> message
    beta: float = math.nan
    on_bound: bool = False
    spread: float = math.nan    # (max - min) DIFF / measured Q over the successful points


def paper_beta_scan(subject, prox: str, dist: str, cfg: Config) -> BetaScan:
    lo, hi = cfg.beta_paper_range
    grid = list(np.geomspace(lo, hi, cfg.beta_grid_points))
    R0 = initial_total_resistance(subject, dist, cfg)
    Q_meas = subject[f"{dist}.Q"]
    diff, failures = [], {}
    for beta in grid:
        try:
            sim = simulate_arm(subject, prox, dist, beta, R0, cfg)
            diff.append(abs(Q_meas - sim.mean("radial_mid", "Q")))
        except CosimError as err:
            diff.append(math.nan)
            failures[f"{beta:.4g}"] = str(err)
    scan = BetaScan(f"{prox}-{dist}", [float(b) for b in grid], [float(d) for d in diff],
                    failures)
    d = np.array(diff)
    ok = np.isfinite(d)
    if not ok.any():
        raise EstimationError(f"segment {prox}-{dist}: every run of the paper's beta scan "
                              f"failed; first: {next(iter(failures.values()))}")
    k = int(np.nanargmin(d))
    scan.beta = float(grid[k])
    scan.on_bound = k in (0, len(grid) - 1) or not ok[max(k - 1, 0)] or not ok[min(k + 1, len(grid) - 1)]
    scan.spread = float((np.nanmax(d) - np.nanmin(d)) / Q_meas)
    return scan


@dataclass
class ResistanceEstimate:
    R_tot: float
    R_p: float
    R_d: float
    R_tot_sd: float
    per_segment: dict = field(default_factory=dict)    # segment -> (P_distal, Q, R_tot)
    sims: dict = field(default_factory=dict)


def rcr_resistances(subject, beta: float, cfg: Config, *, rule: str = "paper",
                    outlet: dict | None = None) -> ResistanceEstimate:
    """Algorithm 1, second part, averaged over both segments.

    ``rule="paper"``: ``R_tot = P_distal / Q`` with the distal RCRs at ``R_tot0`` (as printed).
    ``rule="cuff"`` (identifiable chain): the distal pressure is the cuff MAP less the
    simulated mean drop from the brachial to the radial site, ``R_tot = (MAP - (P_prox -
    P_distal)) / Q``; with the RCRs at ``outlet[segment]`` (default ``R_tot0``). The printed
    rule takes the distal pressure that the assumed ``R_tot0`` produces, which is the cuff
    pressure at the radial end only if the arm had no pressure drop.
    """
    per, sims, R = {}, {}, []
    MAP = mean_pressure(subject, cfg)
    for prox, dist in SEGMENTS:
        seg = f"{prox}-{dist}"
        R_out = (outlet or {}).get(seg) or initial_total_resistance(subject, dist, cfg)
        sim = simulate_arm(subject, prox, dist, beta, R_out, cfg)
        P = sim.mean("distal", "P") - cfg.P_venous
        if rule == "cuff":
            P = MAP - (sim.mean("proximal", "P") - sim.mean("distal", "P")) - cfg.P_venous
        Q = subject[f"{dist}.Q"]
        per[seg] = (P, Q, P / Q)
        sims[seg] = sim
        R.append(P / Q)
    R_tot = float(np.mean(R))
    map_sd = cfg.map_sd * (1 if subject.mean_pressure is not None else 2)
    rel = math.hypot(cfg.flow_cv / math.sqrt(len(R)), map_sd / MAP)
    return ResistanceEstimate(R_tot, cfg.R_p_fraction * R_tot, (1 - cfg.R_p_fraction) * R_tot,
                              R_tot * rel, per, sims)


# -- Algorithm 2 ---------------------------------------------------------------------------
def hepatic_artery_area(subject, cfg: Config) -> float:
    if cfg.ha_area_rule == "mean_brachial":
        return 0.5 * (subject.area("d") + subject.area("h"))
    if cfg.ha_area_rule in ("d", "h"):
        return subject.area(cfg.ha_area_rule)
    raise InputError("unknown hepatic-artery area rule", key="ha_area_rule",
                     value=cfg.ha_area_rule, allowed="mean_brachial, d, h")


def abdomen_layout(subject, beta: float, cfg: Config) -> Layout:
    L = cfg.abdomen_length
    Ao = subject.area("o")
    return Layout(
        (VesselLayout("abdominal_aorta_A", "o", "bifurcation", L, Ao, beta, cfg.P0),
         VesselLayout("hepatic_artery", "bifurcation", "i", L, hepatic_artery_area(subject, cfg),
                      beta, cfg.P0),
         VesselLayout("abdominal_aorta_B", "bifurcation", "t", L, 0.5 * Ao, beta, cfg.P0)),
        (("o", "abdominal_aorta_A", 0.0), ("ha_start", "hepatic_artery", 0.0),
         ("i", "hepatic_artery", 1.0)))


@dataclass
class LiverEstimate:
    P_a: float
    Q_a: float
    Q_pv: float
    Q_v: float
    P_t: float
    R_ha: float
    R_pv: float
    R_l: float
    sd: dict
    sim: Simulation


def liver_resistances(subject, beta: float, R_p: float, R_d: float, cfg: Config) -> LiverEstimate:
    """Algorithm 2."""
    if not cfg.P_pv > cfg.P_v:
        raise EstimationError(
            f"the portal pressure P_pv = {cfg.P_pv:g} Pa is not above the hepatic-vein pressure "
            f"P_v = {cfg.P_v:g} Pa: R_pv and R_l would not be positive (ERRATA item 12); "
            "physiological values are P_pv 5-10 mmHg, P_v 3-4 mmHg")
    inflow = site_waveform(subject, "o").table(source=f"{subject.id} site o")
    conditions = {"o": Velocity(inflow), "i": RCR(R_p, R_d, cfg.C_ha, cfg.P_venous),
                  "t": NonReflecting()}
    sim = simulate_network(abdomen_layout(subject, beta, cfg), conditions, abdomen_blood(cfg),
                           subject.period, dx=min(cfg.dx, cfg.abdomen_length / 5),
                           order=cfg.order, tolerance=cfg.tolerance,
                           max_cycles=cfg.max_cycles, sample_interval=cfg.sample_interval)
    P_a, Q_a = sim.mean("i", "P"), sim.mean("i", "Q")
    if not Q_a > 0:
        raise EstimationError(f"the simulated hepatic-artery flow is not positive "
                              f"({Q_a:.4g} m^3/s)")
    Q_pv = cfg.portal_flow_ratio * Q_a
    Q_v = Q_a + Q_pv
    P_t = cfg.P_pv - cfg.portal_drop_fraction * (cfg.P_pv - cfg.P_v)
    R_ha, R_pv, R_l = (P_a - P_t) / Q_a, (cfg.P_pv - P_t) / Q_pv, (P_t - cfg.P_v) / Q_v
    # first-order propagation: Q_a with the flow CV, P_pv and P_v with venous_sd
    f, s = cfg.portal_drop_fraction, cfg.venous_sd
    sd_pt = s * math.hypot(1 - f, f)
    sd = {"R_ha": R_ha * math.hypot(cfg.flow_cv, sd_pt / (P_a - P_t)),
          "R_pv": R_pv * math.hypot(cfg.flow_cv, s * f * math.sqrt(2) / (cfg.P_pv - P_t)),
          "R_l": R_l * math.hypot(cfg.flow_cv, s * (1 - f) * math.sqrt(2) / (P_t - cfg.P_v))}
    return LiverEstimate(P_a, Q_a, Q_pv, Q_v, P_t, R_ha, R_pv, R_l, sd, sim)


# -- Algorithm 3 ---------------------------------------------------------------------------
@dataclass
class Validation:
    Q_a: float
    Q_pv: float
    Q_v: float
    Q_n: float
    cardiac_output: float
    venous_return: float
    relative_error: float
    liver_cycles: int


def venous_return(subject, est: LiverEstimate, cfg: Config) -> tuple[Validation, object]:
    """Algorithm 3 with the liver FMU; returns the validation figures and the liver run."""
    params = liver_parameters(est.R_ha, est.R_pv, est.R_l, est.P_t, cfg.liver_set)
    sim = est.sim
    run = run_liver(sim.t, sim.data["i"]["P"], cfg.P_pv, cfg.P_v, params,
                    tolerance=cfg.liver_tolerance)
    Q_o = subject["o.Q"]
    Q_n = Q_o - run.Q_a - run.Q_pv + run.Q_v
    svc = sum(subject[f"{s}.Q"] for s in "defh")
    co, vr = svc + Q_o, svc + Q_n
    return Validation(run.Q_a, run.Q_pv, run.Q_v, Q_n, co, vr, abs(vr - co) / co,
                      run.cycles), run
