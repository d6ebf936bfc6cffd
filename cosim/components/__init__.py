"""0-D components (FMUs) and how they are joined to vessel ends.

* :class:`FMUComponent` (:mod:`cosim.components.fmu`) -- an FMU, checked, loaded and reused;
* :class:`Component`, :class:`Port`, :class:`Link` (:mod:`cosim.components.component`) --
  its inputs and its ports to vessel ends;
* :mod:`cosim.components.library` -- cosim's own FMUs by model name, and the FMU terminals
  that stand in for ``rcr`` and ``resistance`` ends;
* :mod:`cosim.components.steady` -- the warm start of known models.
"""

from cosim.components.component import Component, Link, Port
from cosim.components.fmu import FMUComponent

__all__ = ["Component", "FMUComponent", "Link", "Port"]
