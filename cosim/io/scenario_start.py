"""What both scenario formats do when they build a run: the network with its terminals as
FMUs or native, and the initial state. Apart from :mod:`cosim.io.scenario` so that an openBF
file (:mod:`cosim.io.openbf`) is run without the schema of cosim's format (pydantic: about a
tenth of a second of a small run's start-up)."""

from __future__ import annotations

from cosim.core.errors import InputError
from cosim.model.components.library import has_native_terminals, with_fmu_terminals
from cosim.solve.initial_state import apply_mean_flow_state
from cosim.solve.solver import NetworkSolver


def terminal_network(scen):
    """The scenario's network with its terminals as ``scen.terminals`` says (the FMU network
    is built once per scenario and kept, so its FMU instances are reused)."""
    if scen.terminals not in ("fmu", "native"):
        raise InputError("unknown terminals", key="--terminals", value=scen.terminals,
                         allowed="fmu, native")
    if scen.terminals == "native" or not has_native_terminals(scen.network):
        return scen.network
    if scen._fmu_network is None:
        scen._fmu_network = with_fmu_terminals(scen.network)
    return scen._fmu_network


def start(solver: NetworkSolver, initial_state: str, period, notes: list[str]):
    """Put the solver in its initial state: at rest, or the mean-flow steady state
    (:mod:`cosim.solve.initial_state`)."""
    if initial_state == "mean_flow":
        if not apply_mean_flow_state(solver, period):
            notes.append("initial_state mean_flow not available for these conditions; "
                         "started at rest")
