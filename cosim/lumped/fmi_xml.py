"""``modelDescription.xml`` (FMI 2.0 and FMI 3.0) and ``buildDescription.xml`` (FMI 3.0).

Variables are listed in the value layout of ``cosim_core.h``: parameters, inputs, states,
algebraic outputs, state derivatives, with value references 1, 2, ... (FMI 3.0 adds the
independent variable ``time`` with value reference 0). Parameters have variability
``fixed`` (set them before the end of initialization; ``reset`` to change them between runs).
States and outputs are ``calculated`` from the parameters at initialization.
"""
from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np

from .codegen import nominal_states
from .fmu_docs import nominal_value
from .model import LumpedModel, Variable
from .units import DISPLAY_UNITS, base_exponents

DEFAULT_EXPERIMENT = {"startTime": "0.0", "stopTime": "1.0", "stepSize": "0.001"}
LOG_CATEGORIES = (("logStatusWarning", "Warnings"), ("logStatusError", "Errors: invalid "
                  "parameters, calls in a wrong state, unknown value references"))


def derivative_unit(unit: str | None) -> str | None:
    """Unit of d(x)/dt for a state of unit ``unit`` (Modelica unit syntax)."""
    if not unit:
        return None
    if "/" not in unit:
        return f"{unit}/s"
    num, den = unit.split("/", 1)
    den = den[1:-1] if den.startswith("(") else den
    return f"{num}/({den}.s)"


def _num(x: float) -> str:
    return repr(float(x))


def _attrs(**kw) -> str:
    return "".join(f" {k}={quoteattr(str(v))}" for k, v in kw.items() if v is not None)


class _Layout:
    """Variables with their value references, causality and dependencies."""

    def __init__(self, model: LumpedModel):
        self.model = model
        rows = []  # (var, vr, kind)
        vr = 1
        for kind, vs in (("parameter", model.parameters), ("input", model.inputs),
                         ("state", model.states), ("output", model.outputs)):
            for v in vs:
                rows.append((v, vr, kind))
                vr += 1
        self.state_vr = {v.name: r for v, r, k in rows if k == "state"}
        for v in model.states:
            d = Variable(name=f"der({v.name})", description=f"time derivative of {v.name}",
                         unit=derivative_unit(v.unit))
            rows.append((d, vr, "derivative"))
            vr += 1
        self.rows = rows
        state_nominal = dict(zip((v.name for v in model.states), nominal_states(model)))
        self.nominal = {v.name: nominal_value(v, k, state_nominal) for v, _, k in rows}
        self.input_vrs = [r for _, r, k in rows if k == "input"]
        self.states_vrs = [r for _, r, k in rows if k == "state"]
        self.deriv_vrs = [r for _, r, k in rows if k == "derivative"]
        df, dg = model.dependencies()
        xu = self.states_vrs + self.input_vrs  # column order of the dependency matrices
        self.deps = {}
        for i, r in enumerate(self.deriv_vrs):
            self.deps[r] = [xu[j] for j in np.flatnonzero(df[i])]
        for i, r in enumerate(r for _, r, k in rows if k == "output"):
            self.deps[r] = [xu[j] for j in np.flatnonzero(dg[i])]
        for v, r, k in rows:
            if k == "state" and v.name in model.state_outputs:
                self.deps[r] = [r]

    def causality(self, var: Variable, kind: str) -> tuple[str, str, str | None]:
        if kind == "parameter":
            return "parameter", "fixed", "exact"
        if kind == "input":
            return "input", "continuous", None
        if kind == "state":
            out = var.name in self.model.state_outputs
            return ("output" if out else "local"), "continuous", "calculated"
        return ("output" if kind == "output" else "local"), "continuous", "calculated"

    def units(self) -> list[str]:
        return sorted({v.unit for v, _, _ in self.rows if v.unit})

    def output_vrs(self) -> list[int]:
        return [r for v, r, k in self.rows if self.causality(v, k)[0] == "output"]

    def initial_unknown_vrs(self) -> list[int]:
        return sorted(set(self.output_vrs()) | set(self.states_vrs) | set(self.deriv_vrs))


def _unit_definitions(units: list[str], indent: str) -> list[str]:
    lines = [f"{indent}<UnitDefinitions>"]
    for u in units:
        lines.append(f"{indent}  <Unit{_attrs(name=u)}>")
        lines.append(f"{indent}    <BaseUnit{_attrs(**{k: e for k, e in base_exponents(u).items()})}/>")
        if u in DISPLAY_UNITS:
            name, factor = DISPLAY_UNITS[u]
            lines.append(f"{indent}    <DisplayUnit{_attrs(name=name, factor=_num(factor))}/>")
        lines.append(f"{indent}  </Unit>")
    lines.append(f"{indent}</UnitDefinitions>")
    return lines


def _log_categories(indent: str) -> list[str]:
    return ([f"{indent}<LogCategories>"]
            + [f"{indent}  <Category{_attrs(name=n, description=d)}/>" for n, d in LOG_CATEGORIES]
            + [f"{indent}</LogCategories>"])


def _display_unit(v: Variable) -> str | None:
    return DISPLAY_UNITS[v.unit][0] if v.unit in DISPLAY_UNITS else None


def model_description_fmi2(model: LumpedModel, guid: str, tool: str, version: str,
                           source_files: list[str]) -> str:
    """FMI 2.0 modelDescription.xml with Model Exchange and Co-Simulation."""
    lay = _Layout(model)
    ident = model_identifier(model)
    caps = dict(canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                providesDirectionalDerivative="true")
    sources = ["    <SourceFiles>"] + [f"      <File{_attrs(name=f)}/>" for f in source_files] + \
        ["    </SourceFiles>"]
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         "<fmiModelDescription" + _attrs(
             fmiVersion="2.0", modelName=model.class_name, guid=guid,
             description=model.description, version=version, generationTool=tool,
             variableNamingConvention="flat", numberOfEventIndicators="0") + ">",
         "  <ModelExchange" + _attrs(modelIdentifier=ident, needsExecutionTool="false",
                                     completedIntegratorStepNotNeeded="true",
                                     canBeInstantiatedOnlyOncePerProcess="false",
                                     canNotUseMemoryManagementFunctions="true", **caps) + ">",
         *sources,
         "  </ModelExchange>",
         "  <CoSimulation" + _attrs(modelIdentifier=ident, needsExecutionTool="false",
                                    canHandleVariableCommunicationStepSize="true",
                                    canInterpolateInputs="false", maxOutputDerivativeOrder="0",
                                    canRunAsynchronuously="false",
                                    canBeInstantiatedOnlyOncePerProcess="false",
                                    canNotUseMemoryManagementFunctions="true", **caps) + ">",
         *sources,
         "  </CoSimulation>"]
    L += _unit_definitions(lay.units(), "  ")
    L += _log_categories("  ")
    L.append("  <DefaultExperiment" + _attrs(**DEFAULT_EXPERIMENT) + "/>")
    L.append("  <ModelVariables>")
    index_of_vr = {}
    for i, (v, vr, kind) in enumerate(lay.rows, start=1):
        index_of_vr[vr] = i
        caus, var, init = lay.causality(v, kind)
        L.append(f"    <!-- index {i} -->")
        L.append("    <ScalarVariable" + _attrs(name=v.name, valueReference=vr,
                                                description=v.description or None,
                                                causality=caus, variability=var,
                                                initial=init) + ">")
        real = dict(quantity=v.quantity, unit=v.unit, displayUnit=_display_unit(v))
        if kind in ("parameter", "input"):
            real.update(min=_num(v.min) if v.min is not None else None,
                        max=_num(v.max) if v.max is not None else None)
        if lay.nominal[v.name] is not None:
            real["nominal"] = _num(lay.nominal[v.name])
        if kind in ("parameter", "input"):
            real["start"] = _num(v.start)
        if kind == "derivative":
            state = v.name[4:-1]
            real["derivative"] = index_of_vr[lay.state_vr[state]]
        L.append("      <Real" + _attrs(**real) + "/>")
        L.append("    </ScalarVariable>")
    L.append("  </ModelVariables>")
    L.append("  <ModelStructure>")

    def unknown(vr: int, deps: list[int] | None) -> str:
        kw = {"index": index_of_vr[vr]}
        if deps is not None:
            kw["dependencies"] = " ".join(str(i) for i in sorted(index_of_vr[d] for d in deps))
        return "      <Unknown" + _attrs(**kw) + "/>"

    outs = lay.output_vrs()
    if outs:
        L += ["    <Outputs>"] + [unknown(r, lay.deps[r]) for r in outs] + ["    </Outputs>"]
    if lay.deriv_vrs:
        L += ["    <Derivatives>"] + [unknown(r, lay.deps[r]) for r in lay.deriv_vrs] + \
            ["    </Derivatives>"]
    L += ["    <InitialUnknowns>"] + [unknown(r, None) for r in lay.initial_unknown_vrs()] + \
        ["    </InitialUnknowns>"]
    L += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(L)


def model_description_fmi3(model: LumpedModel, guid: str, tool: str, version: str) -> str:
    """FMI 3.0 modelDescription.xml with Co-Simulation and Model Exchange."""
    lay = _Layout(model)
    ident = model_identifier(model)
    caps = dict(canGetAndSetFMUState="true", canSerializeFMUState="true",
                providesDirectionalDerivatives="true", needsExecutionTool="false",
                canBeInstantiatedOnlyOncePerProcess="false")
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         "<fmiModelDescription" + _attrs(
             fmiVersion="3.0", modelName=model.class_name, instantiationToken=guid,
             description=model.description, version=version, generationTool=tool,
             variableNamingConvention="flat") + ">",
         "  <ModelExchange" + _attrs(modelIdentifier=ident, needsCompletedIntegratorStep="false",
                                     **caps) + "/>",
         "  <CoSimulation" + _attrs(modelIdentifier=ident,
                                    canHandleVariableCommunicationStepSize="true",
                                    maxOutputDerivativeOrder="0", hasEventMode="false",
                                    providesIntermediateUpdate="false",
                                    mightReturnEarlyFromDoStep="false", **caps) + "/>"]
    L += _unit_definitions(sorted(set(lay.units()) | {"s"}), "  ")
    L += _log_categories("  ")
    L.append("  <DefaultExperiment" + _attrs(**DEFAULT_EXPERIMENT) + "/>")
    L.append("  <ModelVariables>")
    L.append("    <Float64" + _attrs(name="time", valueReference=0, description="Simulation time",
                                     causality="independent", variability="continuous",
                                     quantity="Time", unit="s") + "/>")
    for v, vr, kind in lay.rows:
        caus, var, init = lay.causality(v, kind)
        kw = dict(name=v.name, valueReference=vr, description=v.description or None,
                  causality=caus, variability=var, initial=init, quantity=v.quantity,
                  unit=v.unit, displayUnit=_display_unit(v))
        if kind in ("parameter", "input"):
            kw.update(min=_num(v.min) if v.min is not None else None,
                      max=_num(v.max) if v.max is not None else None)
        if lay.nominal[v.name] is not None:
            kw["nominal"] = _num(lay.nominal[v.name])
        if kind in ("parameter", "input"):
            kw["start"] = _num(v.start)
        if kind == "derivative":
            kw["derivative"] = lay.state_vr[v.name[4:-1]]
        L.append("    <Float64" + _attrs(**kw) + "/>")
    L.append("  </ModelVariables>")
    L.append("  <ModelStructure>")
    for r in lay.output_vrs():
        L.append("    <Output" + _attrs(valueReference=r,
                                        dependencies=" ".join(map(str, sorted(lay.deps[r])))) + "/>")
    for r in lay.deriv_vrs:
        L.append("    <ContinuousStateDerivative" + _attrs(
            valueReference=r, dependencies=" ".join(map(str, sorted(lay.deps[r])))) + "/>")
    for r in lay.initial_unknown_vrs():
        L.append("    <InitialUnknown" + _attrs(valueReference=r) + "/>")
    L += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(L)


def build_description_fmi3(model: LumpedModel, source_files: list[str]) -> str:
    """FMI 3.0 sources/buildDescription.xml (a source FMU that other tools can compile)."""
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         '<fmiBuildDescription fmiVersion="3.0">',
         "  <BuildConfiguration" + _attrs(modelIdentifier=model_identifier(model)) + ">",
         '    <SourceFileSet language="C99">']
    L += [f"      <SourceFile{_attrs(name=f)}/>" for f in source_files]
    L += ['      <IncludeDirectory name="."/>', "    </SourceFileSet>",
          '    <Library name="m" external="true" description="C math library"/>', "  </BuildConfiguration>", "</fmiBuildDescription>", ""]
    return "\n".join(L)


def model_identifier(model: LumpedModel) -> str:
    """``Cosim.Organs.Liver`` -> ``Cosim_Organs_Liver`` (FMU and binary name)."""
    return model.class_name.replace(".", "_")
