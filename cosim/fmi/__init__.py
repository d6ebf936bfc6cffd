"""The fmi layer: cosim's one way to check, run and call an FMU (FMI 2.0 and 3.0).

Below every layer that runs an FMU (the FMU build's checks in ``lumped``, the compiled loop's
callers in ``numerics``, the components of ``model``, the clinical circuits, the benchmarks);
imports ``core`` only. Modules, one job each, thin over fmpy as fmpy is over FMI (a call is one
FMI function):

- :mod:`cosim.fmi.archive`: the file before anything runs (zip archive, safe paths, model
  description, a binary for this platform, co-simulation flags; extraction);
- :mod:`cosim.fmi.instance`: :class:`~cosim.fmi.instance.FMUInstance` (one instance by variable
  names: initialize, set, get, step, reset, FMU states, directional derivatives, log messages,
  :class:`~cosim.fmi.instance.FMUError`), its :class:`~cosim.fmi.instance.Stepper` (set, step,
  get through the C functions from Python) and the C functions' addresses;
- :mod:`cosim.fmi.functions`: the slots of the C functions that the compiled loop calls
  (:mod:`cosim.numerics.fmi_calls` calls them);
- :mod:`cosim.fmi.fmu`: :class:`~cosim.fmi.fmu.FMUComponent`, an FMU placed in a scenario
  (checks of the variables a scenario names, units, one instance reset between runs).

FMU files are found through :mod:`cosim.core.resources`.
"""
