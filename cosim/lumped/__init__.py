"""The 0-D (lumped) side of cosim: Modelica organ and terminal models turned into FMUs.

Modules, one job each:

- :mod:`cosim.lumped.model`: the symbolic model (explicit ODE with outputs) shared by all routes.
- :mod:`cosim.lumped.translate`: Modelica source -> rumoca -> Base Modelica -> CasADi ``DaeBuilder``.
- :mod:`cosim.lumped.fallback`: the same models built symbolically with CasADi in Python.
- :mod:`cosim.lumped.codegen`: C code of the model functions and Jacobians (CasADi) and tables.
- :mod:`cosim.lumped.fmi_xml`: ``modelDescription.xml`` for FMI 2.0 and FMI 3.0.
- :mod:`cosim.lumped.package`: compile with the system C compiler and zip reproducibly.
- :mod:`cosim.lumped.build`: ``build_fmus`` (the ``cosim build-fmus`` command) and the manifest.
- :mod:`cosim.lumped.omc`: the optional OpenModelica export (when ``omc`` is on PATH).
- :mod:`cosim.lumped.parameter_sets`: named parameter sets of the models.
- :mod:`cosim.lumped.closed_loop`: a 0-D closed circulation of the organ models.

The built FMUs are run through :mod:`cosim.fmi` (``FMUInstance``), found through
:mod:`cosim.core.resources`; :mod:`benchmarks.fmu_python` measures their cost per step.

The FMI implementation in C is in ``cosim/lumped/c/`` (see ``cosim_core.h``); the models'
equations are in ``modelica/Cosim/``; the user documentation is ``docs/organ-models.md``.
"""
