"""The parameters of the physiological forward model, and the model they drive.

``Parameters``: stiffness factor ``s`` (:mod:`.stiffness`), the outlets' total resistances
``R`` [Pa s/m^3] (node -> value), total peripheral compliance ``C_T`` [m^3/Pa], cardiac output
``CO`` [m^3/s] (the root inflow's mean), the hepatic arterial compliance factor ``k_ha``
(:mod:`.terminals`), the liver's ``R_l``, ``R_pv``, ``P_v`` (:mod:`.liver`) and the target
regional flows (which set the compliance shares and the liver's sinusoidal pressure).

The summary quantities compared in the twin experiment and reported per subject:
``R_T = 1 / sum_i (1 / R_i)`` (total peripheral resistance), ``R_ha = R["liver"]``,
``s``, ``C_T``, ``CO``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from . import anatomy, terminals
from .liver import LiverParameters
from .model import SubjectModel
from .stiffness import wave_speed


@dataclass(frozen=True)
class Parameters:
    s: float
    R: dict
    C_T: float
    CO: float
    flows: dict
    k_ha: float = terminals.K_HA
    liver: LiverParameters = field(default_factory=LiverParameters)

    @property
    def R_T(self) -> float:
        return 1.0 / sum(1.0 / r for r in self.R.values())

    @property
    def R_ha(self) -> float:
        return self.R["liver"]

    @property
    def P_t(self) -> float:
        return self.liver.sinusoidal_pressure(self.flows["liver"], self.flows["gut"])

    def scaled(self, name: str, f: float) -> "Parameters":
        """A copy with one log-parameter scaled by ``f`` (``R_T`` scales every ``R_i``; ``CO``
        the inflow and every target flow together, so the regional shares stay)."""
        if name == "s":
            return replace(self, s=self.s * f)
        if name == "C_T":
            return replace(self, C_T=self.C_T * f)
        if name == "R_T":
            return replace(self, R={k: v * f for k, v in self.R.items()})
        if name == "R_ha":
            return replace(self, R={**self.R, "liver": self.R["liver"] * f})
        if name == "CO":
            return replace(self, CO=self.CO * f, flows={k: v * f for k, v in self.flows.items()})
        if name == "k_ha":
            return replace(self, k_ha=self.k_ha * f)
        if name == "R_l":
            return replace(self, liver=replace(self.liver, R_l=self.liver.R_l * f))
        if name == "R_pv":
            return replace(self, liver=replace(self.liver, R_pv=self.liver.R_pv * f))
        raise KeyError(name)

    def summary(self) -> dict:
        return {"s": self.s, "R_T": self.R_T, "C_T": self.C_T, "CO": self.CO,
                "R_ha": self.R_ha, "k_ha": self.k_ha, "R_l": self.liver.R_l,
                "R_pv": self.liver.R_pv}


def radii_of(subject) -> dict:
    return {g.name: anatomy.radius(g, subject) for g in anatomy.SEGMENTS}


def build(radii: dict, period: float, p: Parameters) -> SubjectModel:
    dummy = {n: (1.0, r, 1e-10, 0.0) for n, r in p.R.items()}
    m = SubjectModel(radii, period, p.s, p.CO, dummy)
    apply(m, p)
    return m


def apply(m: SubjectModel, p: Parameters) -> None:
    """Set ``p`` into the model in place."""
    m.set_stiffness(p.s)
    m.set_cardiac_output(p.CO)
    m.set_terminals(terminals.windkessels(m, p.R, p.C_T, p.flows, p.P_t, p.k_ha))


def initial_resistances(MAP: float, flows: dict, P_t: float) -> dict:
    return {n: (MAP - (P_t if n == "liver" else terminals.P_VENOUS)) / q
            for n, q in flows.items()}


def population_compliance(MAP: float, CO: float, tau: float = 1.4) -> float:
    """``C_T = tau / R_T`` with the population time constant ``tau`` [s]."""
    return tau * CO / (MAP - terminals.P_VENOUS)


def wave_speed_path(radii: dict, s: float, rho: float, vessels=("r_brachial", "r_radial")) -> float:
    return math.fsum(wave_speed(radii[v], s, rho) for v in vessels) / len(vessels)
