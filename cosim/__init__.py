"""cosim: FMI co-simulation of 1-D blood flow in vessel networks with 0-D organ models.

Internal units are SI throughout (m, s, kg, Pa, m^2, m^3/s); conversion happens only where
data enters (scenario files) or leaves (reports).

The public API, flat::

    import cosim
    outcome = cosim.run_scenario("scenarios/single_artery_cca.yaml", "out/cca")  # = cosim run

    # or step by step
    scen = cosim.load("scenarios/paper_abdominal_aorta_liver.yaml")
    result = cosim.run(scen.solver(), probes=scen.probes(), stop=scen.stop,
                       sample_interval=scen.sample_interval, period=scen.period)

Names are imported on first use (``import cosim`` stays cheap: no numba, no fmpy).
"""

from cosim.core.version import __version__  # noqa: E402  (the one light import)

_API = {
    # descriptions
    "Vessel": "cosim.model.vessel", "Network": "cosim.model.network", "Blood": "cosim.physics.blood",
    # end conditions and waveforms
    "Flow": "cosim.model.boundary_conditions", "Pressure": "cosim.model.boundary_conditions",
    "Area": "cosim.model.boundary_conditions", "Velocity": "cosim.model.boundary_conditions",
    "Closed": "cosim.model.boundary_conditions", "NonReflecting": "cosim.model.boundary_conditions",
    "Reflection": "cosim.model.boundary_conditions", "Resistance": "cosim.model.boundary_conditions",
    "RCR": "cosim.model.boundary_conditions", "Periodic": "cosim.model.boundary_conditions",
    "Constant": "cosim.model.boundary_conditions", "PeriodicTable": "cosim.model.boundary_conditions",
    "FunctionWaveform": "cosim.model.boundary_conditions",
    # 0-D components
    "FMUComponent": "cosim.model.components", "Component": "cosim.model.components",
    "Port": "cosim.model.components", "Link": "cosim.model.components",
    # solving and observing
    "NetworkSolver": "cosim.solve.solver", "VesselSolver": "cosim.solve.solver",
    "PythonMaster": "cosim.solve.master_reference", "run": "cosim.solve.run_loop", "RunResult": "cosim.solve.run_loop",
    "Coupling": "cosim.solve.coupling", "Probe": "cosim.solve.observers", "StopAtTime": "cosim.solve.observers",
    "StopAfterCycles": "cosim.solve.observers", "PeriodicState": "cosim.solve.observers",
    # files
    "load": "cosim.io.loader", "write_result": "cosim.io.results",
    "Scenario": "cosim.io.scenario_protocol",
    # a scenario file run into a folder (what `cosim run` does)
    "run_scenario": "cosim.app.run_scenario", "RunOutcome": "cosim.app.run_scenario",
    # errors
    "CosimError": "cosim.core.errors", "InputError": "cosim.core.errors",
    "NumericalError": "cosim.core.errors", "ComponentError": "cosim.solve.master",
}

__all__ = sorted(_API) + ["__version__"]


def __getattr__(name):
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'cosim' has no attribute {name!r}")
    import importlib
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
