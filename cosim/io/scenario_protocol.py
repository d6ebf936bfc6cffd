"""What a scenario is to the commands: the surface both scenario files implement.

Two kinds of file describe a run: cosim's own scenario format (:class:`cosim.io.scenario.
Scenario`) and openBF's network files, run unchanged (:class:`cosim.io.openbf.OpenBFScenario`).
:func:`cosim.io.loader.load` reads either; what `cosim run`, :func:`cosim.app.run_scenario.
run_scenario` and `cosim compare` use of the result is this protocol, and nothing else. All
quantities are SI (seconds, m, Pa, m^3/s): the files' units are converted when they are read.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import TYPE_CHECKING, Iterator, Protocol, runtime_checkable

from cosim.core.errors import InputError

if TYPE_CHECKING:       # (types only: reading this module loads no solver, no numba)
    from cosim.model.network import Network
    from cosim.model.vessel import Vessel
    from cosim.physics.blood import Blood
    from cosim.solve.observers import Probe, StopRule
    from cosim.solve.solver import NetworkSolver


@runtime_checkable
class Scenario(Protocol):
    """A validated scenario file, ready to build its runs (one solver at a time).

    Attributes: ``name``; ``path`` (the file; messages name it); ``format`` (``"cosim"`` or
    ``"openbf"``: how its flow magnitudes are read by the plausibility checks); ``network``,
    ``vessels``, ``blood``; ``components`` (the 0-D components of the file by name; the
    terminals made FMUs are not among them); ``period`` [s] of the cardiac cycle, or None;
    ``sample_interval`` [s]; ``initial_state`` (``"rest"`` or ``"mean_flow"``); ``plots``
    (the file asks for ``waveforms.png``); ``limits`` (the file keeps the memory and cost
    limits); ``default_terminals`` and, after :meth:`solver`, ``terminals`` (``"fmu"`` or
    ``"native"``: how RCR and resistance ends run); ``warnings`` (plausibility warnings found
    when the file was read)."""

    name: str
    path: Path
    format: str
    network: "Network"
    vessels: list["Vessel"]
    blood: "Blood"
    components: dict
    period: float | None
    sample_interval: float
    initial_state: str
    plots: bool
    limits: bool
    default_terminals: str
    terminals: str
    warnings: list[str]

    @property
    def notes(self) -> list[str]:
        """Notes on the file, and on the last solver built (warm start, terminals)."""

    @property
    def stop(self) -> "StopRule":
        """A new stopping rule (a rule keeps the history of its run)."""

    def solver(self, terminals: str | None = None, threads: int | str | None = None
               ) -> "NetworkSolver":
        """A new solver in the scenario's initial state (``terminals``: ``"fmu"`` or
        ``"native"``, default :attr:`default_terminals`; ``threads``: a number or ``"auto"``)."""

    def probes(self) -> list["Probe"]:
        """The probes of a run: x = 0, L/4, L/2, 3L/4, L of every vessel, then the file's."""

    def size_keys(self) -> tuple[str, list[str]]:
        """The key that sets the run's length in time, and per vessel the key that sets its
        cells: the keys a refused cost or memory estimate names."""

    def located(self) -> contextlib.AbstractContextManager:
        """A block whose input errors without a file (raised below the scenario layer: an
        FMU, a component) name this scenario's file."""


@contextlib.contextmanager
def located_in(path: Path) -> Iterator[None]:
    """The :meth:`Scenario.located` of a scenario read from ``path``."""
    try:
        yield
    except InputError as err:
        if err.source:
            raise
        raise InputError(str(err), source=str(path)) from None
