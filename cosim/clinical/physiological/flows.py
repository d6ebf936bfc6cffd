"""Regional flow targets of the outlets from a subject's readings, and the cardiac output.

Each outlet bed of :data:`.anatomy.OUTLETS` gets a mean flow [m^3/s]:

* heads: the carotid flows ``e.Q``, ``f.Q``; hands: the radial flows ``c.Q``, ``g.Q`` and the
  ulnar flow ``brachial - radial`` (``d.Q - c.Q``, ``h.Q - g.Q``); when a brachial flow is not
  at least 1.25 x its radial flow (readings that are not mass-consistent, as in the paper-era
  cohort file) the ulnar flow is taken equal to the radial one and a note says so;
* liver (hepatic artery): ``ha.MV x pi ha.D^2 / 4`` (time-averaged mean velocity), else the
  population value 300 ml/min (Carlisle et al. 1992: 3.5-6.9 ml/min/kg);
* gut and spleen: the portal flow ``pv.MV x pi pv.D^2 / 4`` (the splanchnic arterial inflow
  leaves through the portal vein), else the population 864 ml/min (Brown et al. 1989);
* kidneys and lower body: ``o.Q`` less the two above; when that is below 1.5 L/min (renal
  ~1.1 plus legs ~0.6 L/min at rest) ``o.Q`` is not mass-consistent with the hepatic readings,
  the lower body gets 1.5 L/min and a note says so.

The cardiac output is the sum (the network has no other outlet): the paper's definition
``Q_d + Q_e + Q_f + Q_h + Q_o`` when the readings are mass-consistent.
"""
from __future__ import annotations

import math

ML_MIN = 1e-6 / 60.0
HA_POPULATION = 300 * ML_MIN
PORTAL_POPULATION = 864 * ML_MIN
LOWER_BODY_MIN = 1500 * ML_MIN


def hepatic_artery_flow(subject) -> tuple[float, bool]:
    """(Q_ha [m^3/s], measured?)."""
    mv, D = subject.get("ha.MV"), subject.get("ha.D")
    if mv is not None and D is not None:
        return mv * math.pi * D * D / 4.0, True
    return HA_POPULATION, False


def portal_flow(subject) -> tuple[float, bool]:
    mv, D = subject.get("pv.MV"), subject.get("pv.D")
    if mv is not None and D is not None:
        return mv * math.pi * D * D / 4.0, True
    return PORTAL_POPULATION, False


def regional_flows(subject) -> tuple[dict, list]:
    """Outlet node -> mean flow [m^3/s], and notes on substituted readings."""
    notes, q = [], {}
    q["r_carotid_out"], q["l_carotid_out"] = subject["e.Q"], subject["f.Q"]
    for side, (b, r) in (("r", ("d", "c")), ("l", ("h", "g"))):
        Qb, Qr = subject[f"{b}.Q"], subject[f"{r}.Q"]
        q[f"{side}_radial_out"] = Qr
        if Qb >= 1.25 * Qr:
            q[f"{side}_ulnar_out"] = Qb - Qr
        else:
            q[f"{side}_ulnar_out"] = Qr
            notes.append(f"{b}.Q = {Qb / ML_MIN:.0f} ml/min is not 1.25 x {r}.Q = "
                         f"{Qr / ML_MIN:.0f} ml/min: ulnar flow taken equal to the radial flow")
    q["liver"], m_ha = hepatic_artery_flow(subject)
    q["gut"], m_pv = portal_flow(subject)
    if not m_ha:
        notes.append("no hepatic-artery Doppler (ha.MV, ha.D): population flow 300 ml/min")
    if not m_pv:
        notes.append("no portal Doppler (pv.MV, pv.D): population portal flow 864 ml/min")
    lower = subject["o.Q"] - q["liver"] - q["gut"]
    if lower < LOWER_BODY_MIN:
        notes.append(f"o.Q = {subject['o.Q'] / ML_MIN:.0f} ml/min leaves "
                     f"{lower / ML_MIN:.0f} ml/min below the hepatic and portal flows: lower "
                     "body set to 1500 ml/min (o.Q not used)")
        lower = LOWER_BODY_MIN
    q["lower_body"] = lower
    return q, notes


READINGS = ("o.Q", "d.Q", "h.Q", "c.Q", "g.Q", "e.Q", "f.Q", "ha.MV", "ha.D", "pv.MV", "pv.D")


class _Perturbed:
    def __init__(self, subject, column, delta):
        self.s, self.c, self.d = subject, column, delta

    def get(self, k, default=None):
        v = self.s.get(k, default)
        return v + self.d if k == self.c and v is not None else v

    def __getitem__(self, k):
        v = self.s[k]
        return v + self.d if k == self.c else v


def flow_sd(subject, sd_of) -> dict:
    """Standard deviations of the cardiac output and of the hepatic-artery flow [m^3/s], and
    their covariance ``cov`` [m^6/s^2], propagated from the readings' (``sd_of(column,
    value)``) through :func:`regional_flows` (first order, one reading at a time), so that a
    reading that several targets share (o.Q) counts once with its full error."""
    base, _ = regional_flows(subject)
    co0, ha0 = sum(base.values()), base["liver"]
    v_co = v_ha = c = 0.0
    for k in READINGS:
        x = subject.get(k)
        if x is None:
            continue
        q, _ = regional_flows(_Perturbed(subject, k, sd_of(k, x)))
        dco, dha = sum(q.values()) - co0, q["liver"] - ha0
        v_co += dco ** 2
        v_ha += dha ** 2
        c += dco * dha
    if subject.get("ha.MV") is None or subject.get("ha.D") is None:
        v_ha += (0.5 * ha0) ** 2          # population hepatic-artery flow: 50 %
    return {"CO": v_co ** 0.5, "Q_ha": v_ha ** 0.5, "cov": c}
