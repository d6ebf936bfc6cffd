"""cosim's own FMUs by model name, and FMU terminals in place of native ``rcr``/``resistance``.

A scenario names one of cosim's models (``Cosim.Terminals.RCR``, ``Cosim.Organs.Liver``, ...)
instead of a path; it resolves to the FMU built into ``fmus/fmi2/`` or ``fmus/fmi3/``. For these
models the ports are known, so a vessel end can name the component alone:

=============================  =========  =========
model                          flow       pressure
=============================  =========  =========
Cosim.Terminals.RCR            Q_in (in)  P_in (out)
Cosim.Terminals.Resistance     Q_in (in)  P_in (out)
Cosim.Terminals.RCRPressureInput  Q_in (out)  P_in (in)
Cosim.Organs.Liver             Q_a (out)  P_a (in)
=============================  =========  =========

:func:`with_fmu_terminals` replaces every native RCR and resistance end of a network by a port
to its own instance of the RCR or resistance FMU with the same parameters: the default of
scenario files and openBF files (``terminals: native`` keeps the compiled native terminals).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from cosim.model import boundary_conditions as bc
from cosim.model.components.component import Component, Port
from cosim.fmi.fmu import FMUComponent
from cosim.core import resources

KNOWN_PORTS = {
    "Cosim.Terminals.RCR": ("Q_in", "P_in"),
    "Cosim.Terminals.Resistance": ("Q_in", "P_in"),
    "Cosim.Terminals.RCRPressureInput": ("Q_in", "P_in"),
    "Cosim.Organs.Liver": ("Q_a", "P_a"),
}


@dataclass(frozen=True)
class Threshold:
    """A clinical threshold on the cycle mean of a model's variable: above ``above`` [SI] it
    means ``meaning`` (``source``: where the threshold comes from)."""

    variable: str
    above: float
    meaning: str
    source: str


#: thresholds that reports flag, per cosim model
THRESHOLDS = {
    "Cosim.Organs.LiverPortalFlow": (
        Threshold("P_pv", 20.0 * 133.322387415,
                  "portal hypertension: after a hepatectomy, a portal pressure above about "
                  "20 mmHg predicts post-hepatectomy liver failure",
                  "Allard et al. 2013 (Ann Surg 258:822): 21-22 mmHg at the end of major "
                  "hepatectomy predicted liver failure and 90-day mortality; "
                  "data/hepatectomy/measurements.csv"),
    ),
}


def flags(model_name: str, component: str, means: dict[str, float]) -> list[str]:
    """The thresholds of ``model_name`` that the cycle means ``means`` ({variable: SI})
    of ``component`` pass, as one line each."""
    out = []
    for th in THRESHOLDS.get(model_name, ()):
        value = means.get(th.variable)
        if value is not None and value > th.above:
            out.append(f"{component}.{th.variable} = {value / 133.322387415:.1f} mmHg above "
                       f"{th.above / 133.322387415:.0f} mmHg: {th.meaning} ({th.source})")
    return out


def model_fmu(model: str, fmi: str = "2.0") -> Path:
    """The built FMU of one of cosim's models (:func:`cosim.core.resources.fmu_file`)."""
    return resources.fmu_file(model, fmi)


def is_model_name(ref: str) -> bool:
    return ref.startswith("Cosim.") and not ref.endswith(".fmu")


def resolve(ref: str, base: Path, fmi: str = "2.0") -> Path:
    """An FMU reference of a scenario: one of cosim's model names, or a path relative to
    the scenario's folder."""
    if is_model_name(ref):
        return model_fmu(ref, fmi)
    p = Path(ref)
    return p if p.is_absolute() else base / p


def default_ports(model: str):
    """(flow, pressure) variable names of a known model's vessel port, or None."""
    return KNOWN_PORTS.get(model)


def terminal_port(cond, name: str, fmi: str = "2.0") -> Port | None:
    """The FMU twin of a native RCR or resistance end (None for other conditions)."""
    if isinstance(cond, bc.RCR):
        fmu = FMUComponent(model_fmu("Cosim.Terminals.RCR", fmi), name,
                           {"R_p": cond.R_p, "R_d": cond.R_d, "C": cond.C, "P_out": cond.P_out,
                            "P_C_0": cond.P_C0})
    elif isinstance(cond, bc.Resistance):
        fmu = FMUComponent(model_fmu("Cosim.Terminals.Resistance", fmi), name,
                           {"R": cond.R, "P_out": cond.P_out})
    else:
        return None
    port = Port(Component(fmu), flow="Q_in", pressure="P_in")
    port.native = cond
    return port


def _terminal_name(network, i, side) -> str:
    node = network.nodes[i][side] if network.nodes else f"{network.vessels[i].name}.{side}"
    return f"terminal {node}"


def terminal_names(network) -> list[str]:
    """The names :func:`with_fmu_terminals` gives the FMU terminals of a network."""
    return [_terminal_name(network, i, side) for (i, side), c in network.conditions.items()
            if isinstance(c, (bc.RCR, bc.Resistance))]


def check_terminal_fmus(network, fmi: str = "2.0") -> None:
    """The InputError of :func:`model_fmu` if an FMU that :func:`with_fmu_terminals` needs is not
    built (checked before the kernels compile, so that the error comes in seconds)."""
    for c in network.conditions.values():
        if isinstance(c, bc.RCR):
            model_fmu("Cosim.Terminals.RCR", fmi)
        elif isinstance(c, bc.Resistance):
            model_fmu("Cosim.Terminals.Resistance", fmi)


def with_fmu_terminals(network, fmi: str = "2.0"):
    """The network with every native RCR and resistance end replaced by its FMU twin; each
    component is named after its node (``terminal <node>``)."""
    conditions = {}
    for (i, side), cond in network.conditions.items():
        port = terminal_port(cond, _terminal_name(network, i, side), fmi)
        conditions[(i, side)] = port if port is not None else cond
    return replace(network, conditions=conditions)


def has_native_terminals(network) -> bool:
    return any(isinstance(c, (bc.RCR, bc.Resistance)) for c in network.conditions.values())
