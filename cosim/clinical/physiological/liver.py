"""The liver at the end of the hepatic artery.

The hepatic artery's 1-D vessel ends in the intrahepatic arterial tree, a three-element
Windkessel ``R_p = Z_0`` (the vessel's characteristic impedance ``rho c0 / A0``), ``C_ha``,
``R_d = R_ha - Z_0``, which drains into the liver's sinusoidal (tissue) pressure ``P_t``.
The liver itself is cosim's ``Cosim.Organs.Liver`` (``docs/organ-models.md``: the lobes'
``C_l M dP_t/dt = Q_a + Q_pv - Q_v`` with ``Q_a = (P_a - P_t)/R_ha``,
``Q_pv = (P_pv - P_t)/R_pv``, ``Q_v = (P_t - P_v)/R_l``), here fed by the measured portal
flow ``Q_pv`` (the portal pressure is an output, ``P_pv = P_t + R_pv Q_pv``, not the central
venous pressure):

    P_t  = P_v + R_l (Q_a + Q_pv)          (periodic mean; with C_l M = 11 ml/kPa its pulsation
                                            under the arterial inflow is below 0.1 mmHg)
    P_pv = P_t + R_pv Q_pv

so during the 1-D runs the hepatic artery's Windkessel drains to the constant ``P_t`` (exact
in the mean, the liver's pulsation neglected), and after the calibration the FMU is run under
the simulated intrahepatic arterial pressure (:func:`check_with_fmu`) and must give the same
flows. ``LIVER_MODEL`` names the FMU; ``Cosim.Organs.LiverPortalFlow`` (portal flow in, portal
pressure out; branch ``organs``) with its buffer response and recruitment off is the same
circuit: the swap is that name and passing ``Q_pv`` instead of ``P_pv`` in
:func:`check_with_fmu`.

Population values (fixed: not identifiable from non-invasive readings, :mod:`.identifiability`):
hepatic-vein pressure ``P_v = 4 mmHg`` (central venous pressure 2-6 mmHg), sinusoid-to-vein
drop 3 mmHg at 1.2 L/min (``R_l = 2.0e7 Pa s/m^3``; normal HVPG 1-5 mmHg), portal-to-sinusoid
drop 2 mmHg at 0.9 L/min (``R_pv = 1.8e7``; normal portal pressure 5-10 mmHg); sources in
``data/hepatectomy/physiology_intact.csv``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.clinical.liver import liver_parameters, run_liver

MMHG = 133.322387415
LIVER_MODEL = "Cosim.Organs.Liver"
P_V = 4 * MMHG
R_L = 3 * MMHG / (1200e-6 / 60)
R_PV = 2 * MMHG / (900e-6 / 60)


@dataclass(frozen=True)
class LiverParameters:
    R_l: float = R_L
    R_pv: float = R_PV
    P_v: float = P_V

    def sinusoidal_pressure(self, Q_a: float, Q_pv: float) -> float:
        """``P_t = P_v + R_l (Q_a + Q_pv)`` [Pa]."""
        return self.P_v + self.R_l * (Q_a + Q_pv)

    def portal_pressure(self, Q_a: float, Q_pv: float) -> float:
        """``P_pv = P_t + R_pv Q_pv`` [Pa]: the liver's output, not a venous estimate."""
        return self.sinusoidal_pressure(Q_a, Q_pv) + self.R_pv * Q_pv


@dataclass(frozen=True)
class FMUCheck:
    """The liver FMU's periodic cycle (:func:`check_with_fmu`): the mean flows ``Q_a``,
    ``Q_pv``, ``Q_v`` [m^3/s], and the ``setting`` it ran with (SI; for the SSP export,
    ``cosim calibrate --ssp``): ``R_ha = R_d``, ``R_pv``, ``R_l``, ``P_t`` (the lobes' start),
    the inputs ``P_pv``, ``P_v`` and ``P_a``, the cycle mean of ``P_C(t)``."""

    Q_a: float
    Q_pv: float
    Q_v: float
    setting: dict


def check_with_fmu(t: np.ndarray, P_arteriolar: np.ndarray, R_d: float, Q_pv: float,
                   Q_a_mean: float, liver: LiverParameters,
                   liver_set: str = "LiverPhysiological") -> FMUCheck:
    """Run ``LIVER_MODEL`` (the FMU) under the intrahepatic arterial pressure ``P_C(t)`` with
    ``R_ha = R_d`` and the portal pressure that gives the portal flow ``Q_pv``; returns its
    periodic cycle's mean flows and the setting it ran with (:class:`FMUCheck`)."""
    P_pv = liver.portal_pressure(Q_a_mean, Q_pv)
    P_t = liver.sinusoidal_pressure(Q_a_mean, Q_pv)
    params = liver_parameters(R_d, liver.R_pv, liver.R_l, P_t, liver_set)
    run = run_liver(t, P_arteriolar, P_pv, liver.P_v, params)
    setting = {"R_ha": float(R_d), "R_pv": liver.R_pv, "R_l": liver.R_l, "P_t": P_t,
               "P_pv": P_pv, "P_v": liver.P_v,
               "P_a": float(np.trapezoid(P_arteriolar, t) / (t[-1] - t[0]))}
    return FMUCheck(run.Q_a, run.Q_pv, run.Q_v, setting)
