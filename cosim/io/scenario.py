"""Scenario files (YAML): one file describes a whole run. Reference: ``docs/scenario-format.md``.

Loading validates strictly against the schema (:mod:`cosim.io.schema`; unknown keys
forbidden): every error names the file, the key path, the value and what is allowed
(:mod:`cosim.io.schema_messages`). Values may carry units; plain numbers are in the key's
documented default unit. The result is an immutable :class:`Scenario` that builds the
solver, the probes and the stop rule.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from cosim.io.schema import (
    ComponentEnd, ComponentSpec, GaussianWaveform, LinkSpec, PaperCycleWaveform, ScenarioSpec,
    TableWaveform, VesselSpec,
)
from cosim.io.schema_messages import describe
from cosim.model import boundary_conditions as bc
from cosim.model import end_kinds
from cosim.io import limits as lim
from cosim.core.errors import InputError
from cosim.solve.observers import (
    PeriodicState, Probe, StopAfterCycles, StopAtTime, standard_probes,
)
from cosim.physics.blood import Blood
from cosim.model.network import Network
from cosim.solve.threads import max_threads
from cosim.solve.solver import NetworkSolver
from cosim.core.units import to_si
from cosim.model.vessel import Vessel
from cosim.io.scenario_protocol import located_in
from cosim.fmi.fmu import dimension_of
from cosim.lumped import parameter_sets
from cosim.model.components import Component, FMUComponent, Link, Port
from cosim.model.components.library import default_ports, resolve
from cosim.io.scenario_start import start, terminal_network


class EndBuilder:
    """How a scenario's end (its validated spec) becomes its condition, from the kind's record
    (:mod:`cosim.model.end_kinds`): a ``waveform`` key is read in its unit, quantity keys are
    passed by name to the record's condition, a ``component`` end is joined to its component."""

    def __init__(self, record: end_kinds.EndKind):
        self.record = record

    def build(self, scen: "Scenario", e, key: str) -> bc.EndCondition:
        rec = self.record
        if rec.joined:
            return scen._port(e, key)
        waves = [k for k in rec.keys if k.kind == "waveform"]
        if waves:
            w = waves[0]
            return rec.make(scen._waveform(getattr(e, w.name), w.unit, f"{key}.{w.name}"))
        return rec.make(**{k.name: getattr(e, k.name) for k in rec.keys})


END_KIND_BY_NAME = {r.name: EndBuilder(r) for r in end_kinds.scenario_kinds()}
"""{scenario ``type``: its builder}."""


class Scenario:
    """A validated scenario, ready to build its run (the protocol
    :class:`cosim.io.scenario_protocol.Scenario`)."""

    format = "cosim"

    def __init__(self, spec: ScenarioSpec, path: Path, *, limits: bool = True):
        self.spec, self.path, self.base = spec, path, path.parent
        self.limits = limits and not spec.run.no_limits
        lim.check_cells([(f"vessels[{i}]", v.length, v.dx) for i, v in enumerate(spec.vessels)],
                        limits=self.limits, source=str(path))
        try:
            self.blood = Blood(spec.blood.rho, spec.blood.mu, spec.blood.profile_order,
                               spec.blood.friction)
        except InputError as err:
            raise self._located(err, "blood") from None
        self.vessels = [self._vessel(v, f"vessels[{i}]") for i, v in enumerate(spec.vessels)]
        self.components = {name: self._component(name, c) for name, c in spec.components.items()}
        self.network = self._network()
        self._check_components()
        self.period = self._period()
        self._stop()                      # checked here, made anew for every run
        if self.period is not None and spec.run.cycles is not None or spec.run.periodic:
            m = self.period / spec.run.sample_interval
            if abs(m - round(m)) > 1e-6 * m:
                raise self._err("the cardiac period is not a whole number of sample intervals",
                                "run.sample_interval", spec.run.sample_interval,
                                f"a divisor of the period {self.period:g} s")
        self.name = spec.name
        self.initial_state = spec.run.initial_state
        self.sample_interval = spec.run.sample_interval
        self.plots = spec.output.plots
        self.load_notes: list[str] = []
        self.run_notes: list[str] = []
        self._fmu_network = None
        self.default_terminals = spec.numerics.terminals
        self.terminals = self.default_terminals     # (then as the last solver() was asked)
        self.warnings = self._plausibility()

    @property
    def notes(self) -> list[str]:
        """Notes on the file, and on the last solver built (warm start, terminals)."""
        return self.load_notes + self.run_notes

    @property
    def stop(self):
        """A new stopping rule (a rule keeps the history of its run)."""
        return self._stop()

    def _component(self, name: str, c: "ComponentSpec"):
        key = f"components.{name}"
        try:
            path = resolve(c.fmu, self.base, c.fmi)
        except InputError as err:
            raise InputError(str(err).split(": ", 1)[1], source=str(self.path),
                             key=f"{key}.fmu") from None
        try:
            fmu = FMUComponent(path, name, source=str(self.path))
            if c.parameter_set:
                try:
                    ps = parameter_sets.get(c.parameter_set)
                except KeyError as err:
                    raise self._err(str(err.args[0]), f"{key}.parameter_set",
                                    c.parameter_set) from None
                if ps.base != fmu.model_name:
                    raise self._err(f"parameter set {ps.name} is for {ps.base}, not for "
                                    f"{fmu.model_name}", f"{key}.parameter_set", c.parameter_set)
                for k, v in ps.parameters.items():
                    fmu.set_parameter(k, v, key=f"{key}.parameter_set")
            for k, v in c.parameters.items():
                fmu.set_parameter(k, v, key=f"{key}.parameters.{k}")
            comp = Component(fmu, key=key)
            for var, value in c.inputs.items():
                ikey = f"{key}.inputs.{var}"
                if isinstance(value, LinkSpec):
                    src, out = value.source.split(".")
                    comp.set_input(var, Link(src, out))
                elif isinstance(value, (TableWaveform, GaussianWaveform, PaperCycleWaveform)):
                    v = fmu.variable(var, causality="input", key=ikey)
                    comp.set_input(var, self._waveform(value, _si_unit(v), ikey))
                else:
                    comp.set_input(var, value)
        except InputError as err:
            if err.source:
                raise
            raise self._err(str(err), key) from None
        return comp

    def _check_components(self):
        """Every component serves a vessel end, and every FMU input has one source."""
        for name, comp in self.components.items():
            if not comp.ports:
                raise self._err(f"component {name!r} is not joined to any vessel end",
                                f"components.{name}",
                                allowed="a node or end condition {type: component, "
                                        f"component: {name}}}")
            given = set(comp.inputs) | {p.input.name for p in comp.ports}
            inputs = [v.name for v in comp.fmu.variables.values() if v.causality == "input"]
            missing = [v for v in inputs if v not in given]
            if missing:
                raise self._err(f"component {name!r}: input(s) left open: {', '.join(missing)}",
                                f"components.{name}.inputs",
                                allowed="a value, a waveform, {from: <component>.<output>}, or "
                                        "a vessel end joined to it")
            for var, val in comp.inputs.items():
                if isinstance(val, Link):
                    if val.component not in self.components:
                        raise self._err(f"unknown component {val.component!r}",
                                        f"components.{name}.inputs.{var}", val.component,
                                        ", ".join(self.components))
                    self.components[val.component].fmu.variable(
                        val.output, causality="output", key=f"components.{name}.inputs.{var}")

    def _network(self) -> Network:
        spec = self.spec
        single = len(spec.vessels) == 1 and spec.vessels[0].start is None \
            and spec.vessels[0].end is None
        if single:
            if spec.nodes is not None or spec.inlet is None or spec.outlet is None:
                raise self._err("a single vessel without 'from'/'to' nodes needs 'inlet' and "
                                "'outlet' conditions (and no 'nodes')", "inlet",
                                allowed="inlet + outlet, or from/to nodes + nodes")
            return Network.single(self.vessels[0], self._end(spec.inlet, "inlet"),
                                  self._end(spec.outlet, "outlet"))
        if spec.inlet is not None or spec.outlet is not None:
            raise self._err("a network gives its conditions under 'nodes', by node name",
                            "inlet" if spec.inlet is not None else "outlet",
                            allowed="nodes: {<node>: <condition>}")
        for i, v in enumerate(spec.vessels):
            for key, val in (("from", v.start), ("to", v.end)):
                if val is None:
                    raise self._err("missing value: each vessel of a network names its nodes",
                                    f"vessels[{i}].{key}", allowed="a node name")
        conds = {str(k): self._end(e, f"nodes.{k}") for k, e in (spec.nodes or {}).items()}
        return Network.from_nodes(self.vessels, [(str(v.start), str(v.end)) for v in spec.vessels],
                                  conds, source=str(self.path))

    @property
    def vessel(self) -> Vessel:
        return self.vessels[0]

    def _plausibility(self) -> list[str]:
        """Warnings for values far outside their physiological range (:mod:`cosim.io.limits`)."""
        checks = []
        for i, v in enumerate(self.spec.vessels):
            key = f"vessels[{i}]"
            checks.append(("length", f"{key}.length", v.length))
            for k in ("radius", "radius_in", "radius_out"):
                checks.append(("radius", f"{key}.{k}", getattr(v, k)))
            if v.A0 is not None and v.A0 > 0:
                checks.append(("radius", f"{key}.A0 (as a radius)", math.sqrt(v.A0 / math.pi)))
            checks.append(("wall thickness", f"{key}.h0", v.h0))
            checks.append(("Young's modulus", f"{key}.E", v.E))
            checks.append(("stiffness beta", f"{key}.beta", v.beta))
            checks.append(("vein stiffness K", f"{key}.K", v.K))
        if self.period is not None:
            checks.append(("period", "run.period" if self.spec.run.period is not None
                           else "the period of the inflow table (see its time_unit)",
                           self.period))
        found = (lim.implausible(kind, key, value) for kind, key, value in checks
                 if value is not None)
        return [w for w in found if w]

    def size_keys(self) -> tuple[str, list[str]]:
        """The keys that set a run's length in time and each vessel's cells (for the limits)."""
        r = self.spec.run
        time_key = ("run.t_end" if r.t_end is not None else "run.cycles" if r.cycles is not None
                    else "run.periodic.max_cycles")
        return time_key, [f"vessels[{i}].dx" for i in range(len(self.spec.vessels))]

    def located(self):
        """A block whose input errors without a file name this one."""
        return located_in(self.path)

    def _err(self, what, key, value=None, allowed=None):
        return InputError(what, source=str(self.path), key=key, value=value, allowed=allowed)

    def _located(self, err: InputError, key: str) -> InputError:
        """``err`` (raised below the scenario layer) as an error of this file at its full key
        path: a key already under ``key`` is kept (``inlet.flow.unit``), a bare one goes under
        it (``rho`` under ``blood``: ``blood.rho``), and neither is repeated in the text."""
        what = str(err)
        for part in (err.source, err.key):
            if part and what.startswith(f"{part}: "):
                what = what[len(part) + 2:]
        full = key
        if err.key:
            under = err.key == key or err.key.startswith((key + ".", key + "["))
            full = err.key if under else f"{key}.{err.key}"
        return InputError(what, source=str(self.path), key=full)

    def _vessel(self, v: VesselSpec, key: str) -> Vessel:
        shapes = [k for k in ("radius", "A0") if getattr(v, k) is not None]
        taper = v.radius_in is not None or v.radius_out is not None
        if len(shapes) + taper != 1 or (taper and (v.radius_in is None or v.radius_out is None)):
            raise self._err("give the vessel's size as one of: radius, A0, or radius_in and "
                            "radius_out (a linear taper)", f"{key}.radius",
                            allowed="radius | A0 | radius_in + radius_out")
        for k in ("radius", "radius_in", "radius_out", "A0"):
            val = getattr(v, k)
            if val is not None and not val > 0:
                raise self._err("must be positive", f"{key}.{k}", val, "> 0")
        if v.radius is not None:
            A0: Any = math.pi * v.radius**2
        elif v.A0 is not None:
            A0 = v.A0
        else:
            r_in, r_out, L = v.radius_in, v.radius_out, v.length
            A0 = lambda x: math.pi * (r_in + (r_out - r_in) * x / L) ** 2  # noqa: E731
        try:
            if v.law == "artery":
                if v.K is not None:
                    raise self._err("K is the stiffness of a vein; an artery takes beta or E and h0",
                                    f"{key}.K", v.K)
                if v.beta is None and (v.E is None or v.h0 is None):
                    raise self._err("an artery needs beta, or E and h0", f"{key}.beta",
                                    allowed="beta [Pa/m] | E [Pa] + h0 [m]")
                return Vessel.artery(v.name, v.length, v.dx, A0, v.beta, E=v.E, h0=v.h0, P0=v.P0,
                                     inclination=v.inclination)
            if v.K is None or v.beta is not None or v.E is not None:
                raise self._err("a vein needs its stiffness K (and no beta, E)", f"{key}.K",
                                allowed="K [Pa]")
            return Vessel.vein(v.name, v.length, v.dx, A0, v.K, P0=v.P0, inclination=v.inclination)
        except InputError as err:
            if err.source == str(self.path):
                raise
            raise self._located(err, key) from None

    def _waveform(self, w, unit: str, key: str) -> bc.Waveform:
        if isinstance(w, (int, float)) or isinstance(w, str):
            try:
                return bc.Constant(to_si(w, unit))
            except InputError as err:
                raise self._err(str(err), key, w) from None
        if isinstance(w, TableWaveform):
            path = (self.base / w.table)
            scale = to_si(f"1 {w.unit}", unit, key=f"{key}.unit") if w.unit else 1.0
            tscale = to_si(f"1 {w.time_unit}", "s", key=f"{key}.time_unit")
            try:
                return bc.PeriodicTable.from_file(path, scale=scale, time_scale=tscale)
            except InputError as err:    # the table's own fault, named with the key that reads it
                what = str(err)
                if err.source and what.startswith(f"{err.source}: "):
                    what = what[len(err.source) + 2:]
                raise self._err(f"table {path}: {what}", f"{key}.table") from None
        if isinstance(w, PaperCycleWaveform):
            c = w.paper_cycle
            if not c.period > 0:
                raise self._err("must be positive", f"{key}.paper_cycle.period", c.period)
            peak = to_si(c.peak, unit, key=f"{key}.paper_cycle.peak", source=str(self.path))
            low = to_si(c.lowest, unit, key=f"{key}.paper_cycle.lowest", source=str(self.path))
            knots = np.array([0.0, 0.15, 0.25, 0.42, 0.45, 1.0]) * c.period
            return bc.PeriodicTable(knots, [0.0, 0.0, peak, low, 0.0, 0.0],
                                    source=f"paper_cycle({key})")
        g = w.gaussian
        amp = to_si(g.amplitude, unit, key=f"{key}.gaussian.amplitude", source=str(self.path))
        base = to_si(g.baseline, unit, key=f"{key}.gaussian.baseline", source=str(self.path))
        return bc.FunctionWaveform(
            lambda t: base + amp * np.exp(-0.5 * ((t - g.center) / g.width) ** 2),
            name=f"gaussian({key})")

    def _end(self, e, key: str) -> bc.EndCondition:
        try:
            return END_KIND_BY_NAME[e.type].build(self, e, key)
        except InputError as err:
            if err.source:
                raise
            raise self._located(err, key) from None

    def _port(self, e: "ComponentEnd", key: str):
        comp = self.components.get(e.component)
        if comp is None:
            raise self._err("unknown component", f"{key}.component", e.component,
                            ", ".join(self.components) or "none declared under 'components'")
        flow, pressure = e.flow, e.pressure
        if flow is None or pressure is None:
            known = default_ports(comp.fmu.model_name)
            if known is None:
                raise self._err(f"component {e.component!r} ({comp.fmu.model_name}) needs the "
                                "names of its flow and pressure variables", key,
                                allowed="flow: <variable>, pressure: <variable>")
            flow, pressure = flow or known[0], pressure or known[1]
        try:
            return Port(comp, flow=flow, pressure=pressure, key=key,
                        flow_direction=e.flow_direction, volume=e.volume)
        except InputError as err:
            raise InputError(str(err).split(": ", 1)[-1] if err.source else str(err),
                             source=str(self.path), key=key) from None

    def _period(self) -> float | None:
        r = self.spec.run
        if r.period is not None:
            if not r.period > 0:
                raise self._err("must be positive", "run.period", r.period)
            return r.period
        for end in self.network.conditions.values():
            p = getattr(end.waveform, "period", None)
            if p:
                return p
        return None

    def _stop(self):
        r = self.spec.run
        given = [k for k in ("t_end", "cycles", "periodic") if getattr(r, k) is not None]
        if len(given) != 1:
            raise self._err("give exactly one stopping rule", "run",
                            ", ".join(given) or "none", "t_end | cycles | periodic")
        if r.t_end is not None:
            return StopAtTime(r.t_end)
        if self.period is None:
            raise self._err("a stop by cycles needs the cardiac period (no inlet table gives it)",
                            "run.period", allowed="a period in s")
        if r.cycles is not None:
            return StopAfterCycles(self.period, r.cycles)
        return PeriodicState(self.period, r.periodic.tolerance, r.periodic.max_cycles)

    def solver(self, terminals: str | None = None, threads: int | str | None = None
               ) -> NetworkSolver:
        """A new solver in the scenario's initial state. ``terminals``: ``"fmu"`` (RCR and
        resistance ends run as cosim's FMUs) or ``"native"``; default: the file's
        ``numerics.terminals``; ``threads``: default the file's ``numerics.threads``. FMU instances are made once per scenario and reset for every
        solver, so a scenario's solvers run one at a time."""
        n = self.spec.numerics
        friction = {v.name: Blood(self.blood.rho, self.blood.mu, spec.profile_order).K_f
                    for v, spec in zip(self.vessels, self.spec.vessels)
                    if spec.profile_order is not None}
        self.terminals = terminals or n.terminals
        self.run_notes = []
        threads = n.threads if threads is None else threads
        if threads != "auto" and threads > max_threads():
            raise self._err("more threads than numba's pool has", "numerics.threads",
                            threads, f"'auto' or 1 .. {max_threads()} (NUMBA_NUM_THREADS)")
        solver = NetworkSolver(terminal_network(self), self.blood, order=n.order,
                               limiter=n.limiter, dt=n.dt, cfl=n.cfl, friction=friction,
                               interface=n.interface, threads=threads)
        start(solver, self.spec.run.initial_state, self.period, self.run_notes)
        return solver

    def probes(self) -> list[Probe]:
        """x = 0, L/4, L/2, 3L/4, L of every vessel (``<vessel>@x0..4``), then the user's."""
        std = standard_probes(self.vessels)
        names = [v.name for v in self.vessels]
        user = []
        for i, p in enumerate(self.spec.probes):
            vname = p.vessel if p.vessel is not None else (names[0] if len(names) == 1 else None)
            if vname not in names:
                raise self._err("probe in an unknown vessel" if p.vessel else
                                "a probe in a network must name its vessel",
                                f"probes[{i}].vessel", p.vessel, ", ".join(names))
            L = self.vessels[names.index(vname)].length
            if not (0 <= p.x <= L):
                raise self._err(f"probe {p.name!r} lies outside the vessel", f"probes[{i}].x",
                                p.x, f"0 <= x <= {L:g} m")
            user.append(Probe(p.name, p.x, vname))
        return std + user


def _si_unit(v) -> str:
    """The SI unit (pint syntax) of an FMU variable, for reading waveforms of its values."""
    for unit in ("Pa", "m^3/s", "m^2", "m/s", "s", "m^3", "Pa*s/m^3", "m^3/Pa"):
        if v.dimension == dimension_of(unit):
            return unit
    return ""


def from_data(path: Path, data: dict, *, limits: bool = True) -> "Scenario":
    """A cosim scenario from the mapping read from ``path`` (:func:`cosim.io.loader.load` reads
    the file and tells it from an openBF file)."""
    try:
        spec = ScenarioSpec.model_validate(data)
    except ValidationError as err:
        raise InputError(describe(err, data), source=str(path)) from None
    return Scenario(spec, path, limits=limits)
