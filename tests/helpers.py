"""Shared builders of the vessel tests (tests/numerics, tests/model): inviscid blood, the
linear-pulse artery of Boileau benchmark 1, the L1 norm."""

import math

import numpy as np

from cosim.physics.blood import Blood

INVISCID = Blood(rho=1050.0, mu=0.0, friction=0.0)


def boileau_pulse_artery_params():
    """Boileau et al. 2015, benchmark 1: r0 = 1 cm, h0 = 1.5 mm, E = 400 kPa, rho = 1050."""
    r0, h0, E = 0.01, 1.5e-3, 4e5
    A0 = math.pi * r0**2
    beta = 4 / 3 * math.sqrt(math.pi) * E * h0 / A0
    c0 = math.sqrt(beta * math.sqrt(A0) / (2 * 1050.0))
    return A0, beta, c0


def l1(a, b):
    return float(np.mean(np.abs(a - b)))
