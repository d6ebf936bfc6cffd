"""cosim: FMI co-simulation of 1-D blood flow in vessel networks with 0-D organ models.

Internal units are SI throughout (m, s, kg, Pa, m^2, m^3/s); conversion happens only where
data enters (scenario files) or leaves (reports).

The public API, flat::

    import cosim
    scen = cosim.load("scenarios/paper_abdominal_aorta_liver.yaml")
    result = cosim.run(scen.solver(), probes=scen.probes(), stop=scen.stop,
                       sample_interval=scen.sample_interval, period=scen.period)

Names are imported on first use (``import cosim`` stays cheap: no numba, no fmpy).
"""

__version__ = "0.1.0"

_API = {
    # descriptions
    "Vessel": "cosim.vessel", "Network": "cosim.network", "Blood": "cosim.physics.blood",
    # end conditions and waveforms
    "Flow": "cosim.boundary_conditions", "Pressure": "cosim.boundary_conditions",
    "Area": "cosim.boundary_conditions", "Velocity": "cosim.boundary_conditions",
    "Closed": "cosim.boundary_conditions", "NonReflecting": "cosim.boundary_conditions",
    "Reflection": "cosim.boundary_conditions", "Resistance": "cosim.boundary_conditions",
    "RCR": "cosim.boundary_conditions", "Periodic": "cosim.boundary_conditions",
    "Constant": "cosim.boundary_conditions", "PeriodicTable": "cosim.boundary_conditions",
    "FunctionWaveform": "cosim.boundary_conditions",
    # 0-D components
    "FMUComponent": "cosim.components", "Component": "cosim.components",
    "Port": "cosim.components", "Link": "cosim.components",
    # solving and observing
    "NetworkSolver": "cosim.solver", "VesselSolver": "cosim.solver",
    "PythonMaster": "cosim.master", "run": "cosim.run", "RunResult": "cosim.run",
    "Probe": "cosim.observers", "StopAtTime": "cosim.observers",
    "StopAfterCycles": "cosim.observers", "PeriodicState": "cosim.observers",
    # files
    "load": "cosim.scenario", "write_result": "cosim.results",
    # errors
    "CosimError": "cosim.errors", "InputError": "cosim.errors",
    "NumericalError": "cosim.errors", "ComponentError": "cosim.master",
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
