"""0-D components (FMUs) and how they are joined to vessel ends.

* :class:`FMUComponent` (:mod:`cosim.fmi.fmu`) -- an FMU, checked, loaded and reused;
* :class:`Component`, :class:`Port`, :class:`Link` (:mod:`cosim.model.components.component`) --
  its inputs and its ports to vessel ends;
* :mod:`cosim.model.components.library` -- cosim's own FMUs by model name, and the FMU terminals
  that stand in for ``rcr`` and ``resistance`` ends;
* :mod:`cosim.model.components.records` -- one record per cosim organ model (default port,
  steady state for the warm start, terminal twin, thresholds).
"""

from cosim.model.components.component import Component, Link, Port
from cosim.fmi.fmu import FMUComponent

__all__ = ["Component", "FMUComponent", "Link", "Port"]
