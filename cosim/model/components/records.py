"""One record per cosim organ model: the one place that knows a model of ``modelica/Cosim/``.

A record (:class:`OrganModel`) gives, for one model: its name (``Cosim.Organs.Liver``; its
source is ``modelica/Cosim/Organs/Liver.mo`` and its FMU ``fmus/fmi2/Cosim_Organs_Liver.fmu``),
its default vessel port (:class:`PortSpec`: the flow and pressure variables, which one the FMU
takes as input, their SI units), its mean-flow steady state (the warm start), the native end
condition it is the FMU twin of (``rcr`` and ``resistance`` ends run as these FMUs by default),
and the clinical thresholds that reports flag. :mod:`cosim.model.components.library` (model
names, default ports, FMU terminals, thresholds) and the warm start
(:mod:`cosim.model.end_kinds`, :mod:`cosim.solve.initial_state`) read :data:`MODELS` only;
``tests/solve/coupling/test_organ_records.py`` checks every record against its FMU and the docs.

**Steady states** (the warm start, :func:`steady_state`). A port enters the network's mean-flow
steady state as a resistance ``R`` [Pa s/m^3] to a pressure ``P_ref`` [Pa] (``p = P_ref + R q``,
``q`` into the component); afterwards the component's initial state is set to the steady state
that goes with its port's pressure ``p`` and flow ``q``:

* ``Cosim.Terminals.RCR``: ``R = R_p + R_d``, ``P_ref = P_out``; ``P_C_0 = P_out + q R_d``;
* ``Cosim.Terminals.Resistance``: ``R``, ``P_out``;
* ``Cosim.Organs.Liver`` at its hepatic-artery port (``P_a``, ``Q_a``), with the mean portal and
  hepatic-vein pressures ``P_pv``, ``P_v``: every lobe has the tissue pressure
  ``P_t = (g_a P_a + g_pv P_pv + g_l P_v) / (g_a + g_pv + g_l)`` (``g = 1/R``, ERRATA item 10
  at steady state), so ``Q_a = g_a (P_a - P_t)`` is a resistance
  ``R = (g_a + g_pv + g_l) / (g_a (g_pv + g_l))`` to ``P_ref = (g_pv P_pv + g_l P_v)/(g_pv + g_l)``;
  ``P_t_i_0 = P_t``.

Any other model, or a port other than the record's, makes the warm start unavailable (the run
starts at rest, with a note).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

from cosim.model import boundary_conditions as bc

MMHG = 133.322387415
"""1 mmHg in Pa."""


@dataclass(frozen=True)
class PortSpec:
    """A model's default vessel port: the flow variable ``flow`` [m^3/s] (positive into the
    component) and the pressure variable ``pressure`` [Pa]; ``takes`` is the one the FMU has
    as input (``"flow"``: flow in, pressure out, the RCR causality; ``"pressure"``: pressure in,
    flow out)."""

    flow: str
    pressure: str
    takes: str = "flow"

    UNITS = {"flow": "m^3/s", "pressure": "Pa"}

    def causality(self, variable: str) -> str:
        """``input`` or ``output``: the causality the FMU declares for a port variable."""
        role = "flow" if variable == self.flow else "pressure"
        return "input" if role == self.takes else "output"


@dataclass(frozen=True)
class Threshold:
    """A clinical threshold on the cycle mean of a model's variable: above ``above`` [SI] it
    means ``meaning`` (``source``: where the threshold comes from)."""

    variable: str
    above: float
    meaning: str
    source: str


@dataclass(frozen=True)
class OrganModel:
    """One of cosim's organ models (module docstring).

    ``port``: the default vessel port (None: a scenario names the variables);
    ``steady(component, port, period)``: ``(R, P_ref, initial)`` or None, ``initial(p, q)``
    giving the start values of its parameters; ``twin_of``: the native end condition class
    this model stands in for, and ``twin_parameters(cond)``: the FMU parameters of that
    condition; ``thresholds``: what reports flag. What the model is: its section in
    ``docs/organ-models.md``."""

    name: str
    port: Optional[PortSpec] = None
    steady: Optional[Callable] = None
    twin_of: Optional[type] = None
    twin_parameters: Optional[Callable] = None
    thresholds: tuple = ()

    @property
    def source(self) -> str:
        """The Modelica source, relative to ``modelica/``."""
        return self.name.replace(".", "/") + ".mo"

    @property
    def fmu_name(self) -> str:
        return self.name.replace(".", "_") + ".fmu"


# ---- steady states ------------------------------------------------------------------------

def _rcr(comp, port, period):
    rp, rd, pout = (comp.parameter(k) for k in ("R_p", "R_d", "P_out"))

    def initial(p, q):
        return {"P_C_0": pout + q * rd}
    return rp + rd, pout, initial


def _resistance(comp, port, period):
    return comp.parameter("R"), comp.parameter("P_out"), lambda p, q: {}


def _liver(comp, port, period):
    p_pv, p_v = comp.mean_input("P_pv", period), comp.mean_input("P_v", period)
    if p_pv is None or p_v is None:
        return None
    ga, gpv, gl = (1.0 / comp.parameter(k) for k in ("R_ha", "R_pv", "R_l"))
    R = (ga + gpv + gl) / (ga * (gpv + gl))
    p_ref = (gpv * p_pv + gl * p_v) / (gpv + gl)

    def initial(p, q):
        pt = (ga * p + gpv * p_pv + gl * p_v) / (ga + gpv + gl)
        return {"P_t_1_0": pt, "P_t_2_0": pt, "P_t_3_0": pt}
    return R, p_ref, initial


# ---- the records --------------------------------------------------------------------------

_FLOW_IN = PortSpec("Q_in", "P_in", takes="flow")

MODELS: tuple[OrganModel, ...] = (
    OrganModel("Cosim.Terminals.RCR", _FLOW_IN, _rcr, twin_of=bc.RCR,
               twin_parameters=lambda c: {"R_p": c.R_p, "R_d": c.R_d, "C": c.C,
                                          "P_out": c.P_out, "P_C_0": c.P_C0}),
    OrganModel("Cosim.Terminals.Resistance", _FLOW_IN, _resistance, twin_of=bc.Resistance,
               twin_parameters=lambda c: {"R": c.R, "P_out": c.P_out}),
    OrganModel("Cosim.Terminals.RCRPressureInput", PortSpec("Q_in", "P_in", takes="pressure")),
    OrganModel("Cosim.Terminals.RCRVenous"),              # two ports: a scenario names them
    OrganModel("Cosim.Organs.Liver", PortSpec("Q_a", "P_a", takes="pressure"), _liver),
    OrganModel("Cosim.Organs.LiverPortalFlow", thresholds=(   # three ports
        Threshold("P_pv", 20.0 * MMHG,
                  "portal hypertension: after a hepatectomy, a portal pressure above about "
                  "20 mmHg predicts post-hepatectomy liver failure",
                  "Allard et al. 2013 (Ann Surg 258:822): 21-22 mmHg at the end of major "
                  "hepatectomy predicted liver failure and 90-day mortality; "
                  "data/hepatectomy/measurements.csv"),)),
    OrganModel("Cosim.Organs.Heart"),                     # two ports
    OrganModel("Cosim.Organs.Splanchnic"),                # three ports
    OrganModel("Cosim.Organs.SystemicBeds"),              # nine ports
)
"""Every cosim organ model, one record each."""

BY_NAME = {m.name: m for m in MODELS}


def model(name: str) -> OrganModel | None:
    """The record of a cosim model name, or None (another FMU)."""
    return BY_NAME.get(name)


def twin_of(cond) -> OrganModel | None:
    """The record of the FMU that stands in for the native end condition ``cond``, or None."""
    for m in MODELS:
        if m.twin_of is not None and isinstance(cond, m.twin_of):
            return m
    return None


def steady_state(port, period):
    """(R [Pa s/m^3], P_ref [Pa], initial(p, q) -> start values of its parameters) of a port
    in the mean-flow steady state, or None: the port's model has no steady state in its
    record, or the port is not the record's default port."""
    comp = port.component
    m = BY_NAME.get(comp.fmu.model_name)
    if m is None or m.steady is None or m.port is None:
        return None
    if (port.flow, port.pressure) != (m.port.flow, m.port.pressure):
        return None
    return m.steady(comp, port, period)
