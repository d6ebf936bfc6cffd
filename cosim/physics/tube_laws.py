"""Tube laws: the relation between transmural pressure and cross-sectional area of a vessel.

Two laws (paper, `eq:1d_blood_relation`), both with the reference area ``A0`` [m^2], a
stiffness ``k`` and the reference pressure ``P0`` [Pa], all of which may vary along a vessel:

* **artery** (elastic, Sherwin/Formaggia):  ``p = P0 + beta (sqrt(A) - sqrt(A0))`` with
  ``k = beta`` [Pa/m];
* **vein** (collapsible, Shapiro):  ``p = P0 + K (alpha^10 - alpha^(-3/2))``, ``alpha = A/A0``,
  with ``k = K`` [Pa].

For each law this module gives (``rho`` the blood density [kg/m^3]):

* the wave speed ``c^2 = (A/rho) dp/dA`` [m^2/s^2];
* the *pressure integral* ``Pi(A) = int c^2 dA`` [m^4/s^2], the pressure term of the conservative
  momentum flux ``Q^2/A + Pi(A)``. The kinetic scheme uses ``gamma^2 = Pi/A`` (ERRATA item 2):
  arteries ``Pi = beta A^(3/2) / (3 rho)``, so ``gamma^2 = beta sqrt(A) / (3 rho) = (2/3) c^2``;
  veins ``Pi = (K A0 / rho) [10/11 alpha^11 - 3 alpha^(-1/2) - (10/11 eps^11 - 3 eps^(-1/2))]``.
  For veins no integration constant makes ``Pi >= 0`` for every ``A > 0`` (``c^2`` grows like
  ``alpha^(-3/2)`` near collapse, so ``int_0 c^2`` diverges). Following the paper's definition
  ``gamma^2 = (1/A) int_{eps A0}^{A} c^2`` (ERRATA item 3) the constant is fixed so that
  ``Pi(eps A0) = 0``, with ``eps = VEIN_EPS``; a vein squeezed below ``eps A0`` leaves the range of
  the model and stops the run;
* the Riemann-invariant integral ``I(A) = int_{A0}^{A} c/a da`` [m/s], so that the invariants are
  ``W = u +- I(A)``: closed form ``4 (c - c0)`` for arteries, a tabulated quadrature for veins
  (:mod:`cosim.physics.vein_invariant`);
* the area from the pressure (closed form for arteries, safeguarded Newton for veins).

The functions take a law code (``ARTERY`` or ``VEIN``) so that the compiled kernels can carry one
law per vessel; user code uses :class:`ArteryLaw` and :class:`VeinLaw` instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from cosim.core.jit import njit

from cosim.core.errors import InputError
from cosim.physics.vein_invariant import vein_J, vein_J_in_range

ARTERY = 0
VEIN = 1

VEIN_EPS = 0.1
"""Lower bound ``eps`` of the vein's pressure integral: ``Pi(eps A0) = 0`` (see module doc)."""

_VEIN_PI_SHIFT = 10.0 / 11.0 * VEIN_EPS**11 - 3.0 / math.sqrt(VEIN_EPS)


@njit(cache=True, inline="always")
def pressure(law, A, A0, k, P0):
    """Transmural pressure p(A) [Pa]."""
    if law == ARTERY:
        return P0 + k * (math.sqrt(A) - math.sqrt(A0))
    a = A / A0
    a2 = a * a
    a8 = (a2 * a2) * (a2 * a2)
    return P0 + k * (a8 * a2 - 1.0 / (a * math.sqrt(a)))


@njit(cache=True, inline="always")
def dp_dA(law, A, A0, k):
    """Derivative dp/dA [Pa/m^2]."""
    if law == ARTERY:
        return 0.5 * k / math.sqrt(A)
    a = A / A0
    a2 = a * a
    a8 = (a2 * a2) * (a2 * a2)
    return k / A0 * (10.0 * (a8 * a) + 1.5 / (a2 * math.sqrt(a)))


@njit(cache=True, inline="always")
def wave_speed2(law, A, A0, k, rho):
    """Square of the wave speed, c^2 = (A/rho) dp/dA [m^2/s^2]."""
    return A / rho * dp_dA(law, A, A0, k)


@njit(cache=True, inline="always")
def pressure_integral(law, A, A0, k, rho):
    """Pi(A) = int c^2 dA [m^4/s^2]; the kinetic gamma^2 is Pi/A."""
    if law == ARTERY:
        return k * A * math.sqrt(A) / (3.0 * rho)
    a = A / A0
    a2 = a * a
    a8 = (a2 * a2) * (a2 * a2)
    return k * A0 / rho * (10.0 / 11.0 * (a8 * a2 * a) - 3.0 / math.sqrt(a) - _VEIN_PI_SHIFT)


@njit(cache=True, inline="always")
def gamma2(law, A, A0, k, rho):
    """Kinetic gamma^2 = Pi(A)/A [m^2/s^2] (artery: beta sqrt(A) / (3 rho))."""
    if law == ARTERY:
        return k * math.sqrt(A) / (3.0 * rho)
    return pressure_integral(law, A, A0, k, rho) / A


@njit(cache=True, inline="always")
def edge_area(law, A, dp, dpdA, k):
    """Area at pressure p + dp in the same cell [m^2]: exact for arteries,
    ``(sqrt(A) + dp/beta)^2``; for veins the linearisation ``A + dp / (dp/dA)``."""
    if law == ARTERY:
        r = math.sqrt(A) + dp / k
        return r * r if r > 0.0 else 0.0
    return A + dp / dpdA


@njit(cache=True, inline="always")
def invariant_integral(law, A, A0, k, rho):
    """I(A) = int_{A0}^{A} c(a)/a da [m/s]; Riemann invariants are u +- I(A)."""
    if law == ARTERY:
        return 4.0 * math.sqrt(0.5 * k / rho) * (math.sqrt(math.sqrt(A)) - math.sqrt(math.sqrt(A0)))
    return math.sqrt(k / rho) * vein_J(A / A0)


@njit(cache=True, inline="always")
def area_in_range(law, A, A0):
    """Whether the area lies where the tube law (and, for veins, its tables) is defined."""
    if not (A > 0.0):
        return False
    if law == ARTERY:
        return True
    return A > VEIN_EPS * A0 and vein_J_in_range(A / A0)


@njit(cache=True)
def area(law, p, A0, k, P0):
    """Area at pressure p [m^2]; returns a non-positive value if no such area exists."""
    if law == ARTERY:
        r = math.sqrt(A0) + (p - P0) / k
        if r <= 0.0:
            return 0.0
        return r * r
    target = (p - P0) / k
    # Solve exp(10 y) - exp(-1.5 y) = target for y = ln(A/A0): increasing in y.
    if target >= 0.0:
        y = math.log1p(target) / 10.0
    else:
        y = -math.log1p(-target) / 1.5
    for _ in range(60):
        e10 = math.exp(10.0 * y)
        em = math.exp(-1.5 * y)
        f = e10 - em - target
        step = f / (10.0 * e10 + 1.5 * em)
        y -= step
        if abs(step) < 1e-15:
            return A0 * math.exp(y)
    return -1.0


@dataclass(frozen=True)
class TubeLaw:
    """Tube-law parameters of a vessel, per cell (arrays of equal length, SI units).

    Use :class:`ArteryLaw` or :class:`VeinLaw`. Methods accept arrays of areas or pressures.
    """

    A0: np.ndarray
    k: np.ndarray
    P0: np.ndarray
    code = -1
    name = "?"

    def __post_init__(self):
        n = None
        for field in ("A0", "k", "P0"):
            arr = np.atleast_1d(np.asarray(getattr(self, field), dtype=float))
            object.__setattr__(self, field, arr)
        n = max(len(self.A0), len(self.k), len(self.P0))
        for field in ("A0", "k", "P0"):
            arr = getattr(self, field)
            if len(arr) == 1 and n > 1:
                object.__setattr__(self, field, np.full(n, arr[0]))
            elif len(arr) != n:
                raise InputError(f"tube-law parameter arrays differ in length ({len(arr)} vs {n})",
                                 key=field)
            if not np.all(np.isfinite(getattr(self, field))):
                raise InputError("tube-law parameter is not finite", key=field)
        if np.any(self.A0 <= 0):
            raise InputError("reference area must be positive", key="A0",
                             value=float(self.A0.min()), allowed="A0 > 0 [m^2]")
        if np.any(self.k <= 0):
            raise InputError(f"{self.stiffness_name} must be positive", key=self.stiffness_name,
                             value=float(self.k.min()), allowed=f"{self.stiffness_name} > 0")

    stiffness_name = "k"

    def __len__(self):
        return len(self.A0)

    def resampled(self, index):
        """The law at the given cell indices (used to sample a law given on a fine grid)."""
        return type(self)(self.A0[index], self.k[index], self.P0[index])

    # Vectorised conveniences (not used in the hot loop).
    def pressure(self, A):
        return np.vectorize(pressure)(self.code, A, self.A0, self.k, self.P0)

    def area(self, p):
        return np.vectorize(area)(self.code, p, self.A0, self.k, self.P0)

    def wave_speed(self, A, rho):
        return np.sqrt(np.vectorize(wave_speed2)(self.code, A, self.A0, self.k, rho))

    def pressure_integral(self, A, rho):
        return np.vectorize(pressure_integral)(self.code, A, self.A0, self.k, rho)

    def invariant_integral(self, A, rho):
        return np.vectorize(invariant_integral)(self.code, A, self.A0, self.k, rho)


@dataclass(frozen=True)
class ArteryLaw(TubeLaw):
    """Elastic artery, ``p = P0 + beta (sqrt(A) - sqrt(A0))``; ``k = beta`` in Pa/m."""

    code = ARTERY
    name = "artery"
    stiffness_name = "beta"

    @staticmethod
    def beta_from_wall(E, h0, A0):
        """``beta = (4/3) sqrt(pi) E h0 / A0`` [Pa/m] (Boileau et al. 2015, eq. 4) from Young's
        modulus E [Pa], wall thickness h0 [m] and reference area A0 [m^2]."""
        E, h0, A0 = (np.asarray(v, dtype=float) for v in (E, h0, A0))
        for name, v in (("E", E), ("h0", h0), ("A0", A0)):
            if np.any(~np.isfinite(v)) or np.any(v <= 0):
                raise InputError(f"{name} must be positive", key=name, value=float(np.min(v)))
        return 4.0 / 3.0 * np.sqrt(np.pi) * E * h0 / A0


@dataclass(frozen=True)
class VeinLaw(TubeLaw):
    """Collapsible vein, ``p = P0 + K ((A/A0)^10 - (A/A0)^(-3/2))``; ``k = K`` in Pa."""

    code = VEIN
    name = "vein"
    stiffness_name = "K"
