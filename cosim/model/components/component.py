"""Components and ports: how a 0-D model (an FMU) is wired into a vessel network.

* :class:`Component` -- an FMU placed in a run, with the values of its inputs that are not
  joined to vessels: a constant, a waveform (:mod:`cosim.model.boundary_conditions`), or another
  component's output (:class:`Link`).
* :class:`Port` -- the end condition of a vessel end that is joined to a component: it names
  the component's flow variable and pressure variable. Their causality in the FMU decides the
  direction of the exchange: flow input and pressure output (an RCR: the vessel gives the flow
  into the component and receives the pressure), or pressure input and flow output (the liver's
  hepatic artery: the vessel gives the pressure and receives the flow). Flow is positive *into*
  the component. One component may serve several vessel ends (one port each).

The exchange itself is :mod:`cosim.numerics.ports`; the solver's :class:`cosim.solve.coupling.
Coupling` builds the packed data from these objects and starts the FMUs.
"""

from __future__ import annotations

from dataclasses import dataclass

from cosim.model.boundary_conditions import EndCondition, Waveform, as_waveform, mean_of
from cosim.fmi.fmu import FMUComponent
from cosim.core.errors import InputError
from cosim.numerics import codes


@dataclass(frozen=True)
class Link:
    """An input taken from another component's output (Jacobi: its value at t_n)."""

    component: str
    output: str


@dataclass(frozen=True)
class Setting:
    """A constant for an input that is not real-valued (Integer, Boolean, Enumeration, String,
    FMI 3.0's Int8...UInt64, Float32 and Binary), checked against the variable's type
    (:meth:`cosim.fmi.fmu.FMUComponent.typed_constant`) and set once, at initialization."""

    value: object


class Component:
    """An FMU in a run: ``inputs`` maps its other input variables to a number [SI], a string
    with a unit, a :class:`~cosim.model.boundary_conditions.Waveform` or a :class:`Link`; an
    input that is not real-valued takes a constant of its type (an integer, ``True``/``False``,
    an enumeration item's name or value, a text, bytes or their hex digits), kept as a
    :class:`Setting`."""

    def __init__(self, fmu: FMUComponent, inputs: dict | None = None, *, key: str | None = None):
        self.fmu = fmu
        self.name = fmu.name
        self.ports: list[Port] = []
        self.inputs: dict[str, object] = {}
        self.key = key or f"components.{self.name}"
        for var, value in (inputs or {}).items():
            self.set_input(var, value)
        self.initial_parameters: dict[str, float] = {}

    def set_input(self, var: str, value):
        key = f"{self.key}.inputs.{var}"
        v = self.fmu.variable(var, causality="input", key=key, real=False)
        if v.type not in ("Real", "Float64"):
            if isinstance(value, Link) or isinstance(value, Waveform) or callable(value):
                raise InputError(f"component {self.name!r}: input {var!r} is of type {v.type}; "
                                 "it takes a constant only", source=self.fmu.source, key=key,
                                 allowed=f"a constant of type {v.type}")
            self.inputs[var] = Setting(self.fmu.typed_constant(v, value, key))
        elif isinstance(value, Link):
            self.inputs[var] = value
        elif isinstance(value, (Waveform,)) or callable(value):
            self.inputs[var] = as_waveform(value)
        else:
            self.inputs[var] = self.fmu.to_fmu_unit(v, value, key)

    def constant_inputs(self) -> dict[str, float]:
        return {k: v for k, v in self.inputs.items() if isinstance(v, float)}

    def mean_input(self, var: str, period: float | None) -> float | None:
        """The mean of a non-port input (for the warm start); None if it cannot be taken."""
        v = self.inputs.get(var)
        if v is None:
            return self.fmu.variables[var].start
        if isinstance(v, float):
            return v
        if isinstance(v, (Link, Setting)):
            return None
        return mean_of(v, period)

    def parameter(self, name: str) -> float | None:
        """A parameter's value in this run (set, or the FMU's start value)."""
        if name in self.parameters_in_effect():
            return self.parameters_in_effect()[name]
        v = self.fmu.variables.get(name)
        return None if v is None else v.start

    def parameters_in_effect(self) -> dict[str, float]:
        return {**self.fmu.parameters, **self.initial_parameters}

    def __repr__(self):
        return f"Component({self.name!r}, {self.fmu.model_name})"


class Port(EndCondition):
    """A vessel end joined to ``component`` through its ``flow`` and ``pressure`` variables.

    cosim's convention is a flow positive *into* the component; ``flow_direction="out"`` says
    that the FMU's flow variable is positive *out of* it (a heart's aortic outflow, a bed's
    venous outflow): the exchange then negates it (``in_factor``, ``out_factor``: the factors
    from the port's input to the FMU's input variable and from the FMU's output variable to the
    port's output; one of them is the flow's sign, the other 1)."""

    def __init__(self, component: Component, *, flow: str, pressure: str, key: str | None = None,
                 flow_direction: str = "in", volume: str | None = None):
        key = key or component.key
        fmu = component.fmu
        fv = fmu.variable(flow, causality=("input", "output"), key=f"{key}.flow")
        pv = fmu.variable(pressure, causality=("input", "output"), key=f"{key}.pressure")
        fmu.check_quantity(fv, "[flow]", f"{key}.flow")
        fmu.check_quantity(pv, "[pressure]", f"{key}.pressure")
        if fv.causality == "input" and pv.causality == "output":
            self.kind, self.input, self.output = codes.END_PORT_P, fv, pv
        elif pv.causality == "input" and fv.causality == "output":
            self.kind, self.input, self.output = codes.END_PORT_Q, pv, fv
        else:
            raise InputError(
                f"component {component.name!r}: a port needs one input and one output, but "
                f"{flow!r} is an {fv.causality} and {pressure!r} is an {pv.causality}",
                source=fmu.source, key=key,
                allowed="flow input + pressure output, or pressure input + flow output")
        if self.input.name in component.inputs:
            raise InputError(f"component {component.name!r}: input {self.input.name!r} is "
                             "joined to a vessel and also given a value", source=fmu.source,
                             key=f"{component.key}.inputs.{self.input.name}",
                             allowed="one source per input")
        for other in component.ports:
            if other.input.name == self.input.name:
                raise InputError(f"component {component.name!r}: input {self.input.name!r} "
                                 "is joined to two vessel ends", source=fmu.source, key=key,
                                 allowed="one vessel end per port")
        if flow_direction not in ("in", "out"):
            raise InputError("unknown flow direction", source=fmu.source,
                             key=f"{key}.flow_direction", value=flow_direction,
                             allowed="in (the FMU's flow is positive into the component) or out")
        sign = 1.0 if flow_direction == "in" else -1.0
        self.flow_direction = flow_direction
        self.in_factor = sign if self.kind == codes.END_PORT_P else 1.0
        self.out_factor = sign if self.kind == codes.END_PORT_Q else 1.0
        self.volume = None
        if volume is not None:       # the FMU's integral of the port flow: an exact exchange
            self.volume = fmu.variable(volume, causality="output", key=f"{key}.volume")
            fmu.check_quantity(self.volume, "[volume]", f"{key}.volume")
        self.component = component
        self.flow, self.pressure = flow, pressure
        component.ports.append(self)

    def describe(self):
        return (f"component {self.component.name!r} ({self.component.fmu.model_name}, "
                f"{self.input.name} -> {self.output.name})")
