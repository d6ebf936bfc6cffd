"""cosim's own FMUs by model name, and FMU terminals in place of native ``rcr``/``resistance``.

A scenario names one of cosim's models (``Cosim.Terminals.RCR``, ``Cosim.Organs.Liver``, ...)
instead of a path; it resolves to the FMU built into ``fmus/fmi2/`` or ``fmus/fmi3/``. What
cosim knows of each model (its default vessel port, steady state, terminal twin, thresholds)
is its record in :mod:`cosim.model.components.records`; for a model with a default port a
vessel end can name the component alone.

:func:`with_fmu_terminals` replaces every native end condition that a model's record is the
twin of (RCR, resistance) by a port to its own instance of that FMU with the same
parameters: the default of scenario files and openBF files (``terminals: native`` keeps the
compiled native terminals).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from cosim.model.components.component import Component, Port
from cosim.model.components import records
from cosim.fmi.fmu import FMUComponent
from cosim.core import resources

#: thresholds that reports flag, per cosim model (from the records)
THRESHOLDS = {m.name: m.thresholds for m in records.MODELS if m.thresholds}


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
    m = records.model(model)
    return None if m is None or m.port is None else (m.port.flow, m.port.pressure)


def terminal_port(cond, name: str, fmi: str = "2.0") -> Port | None:
    """The FMU twin of a native end condition that a model's record stands in for (RCR,
    resistance); None for other conditions."""
    m = records.twin_of(cond)
    if m is None:
        return None
    fmu = FMUComponent(model_fmu(m.name, fmi), name, m.twin_parameters(cond))
    port = Port(Component(fmu), flow=m.port.flow, pressure=m.port.pressure)
    port.native = cond
    return port


def _terminal_name(network, i, side) -> str:
    node = network.nodes[i][side] if network.nodes else f"{network.vessels[i].name}.{side}"
    return f"terminal {node}"


def terminal_names(network) -> list[str]:
    """The names :func:`with_fmu_terminals` gives the FMU terminals of a network."""
    return [_terminal_name(network, i, side) for (i, side), c in network.conditions.items()
            if records.twin_of(c) is not None]


def check_terminal_fmus(network, fmi: str = "2.0") -> None:
    """The InputError of :func:`model_fmu` if an FMU that :func:`with_fmu_terminals` needs is not
    built (checked before the kernels compile, so that the error comes in seconds)."""
    for c in network.conditions.values():
        m = records.twin_of(c)
        if m is not None:
            model_fmu(m.name, fmi)


def with_fmu_terminals(network, fmi: str = "2.0"):
    """The network with every native end that a record is the twin of (RCR, resistance)
    replaced by its FMU twin; each component is named after its node (``terminal <node>``)."""
    conditions = {}
    for (i, side), cond in network.conditions.items():
        port = terminal_port(cond, _terminal_name(network, i, side), fmi)
        conditions[(i, side)] = port if port is not None else cond
    return replace(network, conditions=conditions)


def has_native_terminals(network) -> bool:
    return any(records.twin_of(c) is not None for c in network.conditions.values())
