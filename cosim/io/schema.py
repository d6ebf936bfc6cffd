"""The schema of scenario files: pydantic models, unknown keys forbidden, values with units.

Reference: ``docs/scenario-format.md``. A value may carry a unit (``"120 mmHg"``); it is
converted to SI here, at the edge (a plain number is in the key's SI unit). The classes of the
vessel-end conditions are made from their records (:mod:`cosim.model.end_kinds`): one class per
kind, discriminated by ``type`` (:func:`end_specs`); :func:`scenario_spec` makes the schema of
a whole file for a list of records (the default: :data:`ScenarioSpec`, from all of them). The
messages for a file that does not validate are :mod:`cosim.io.schema_messages`'s.
"""

from typing import Annotated, Literal, Optional, Union

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, create_model

from cosim.core.units import to_si
from cosim.model import end_kinds


_SI: dict[tuple, float] = {}
"""Values already converted, by (type, value, unit): a network of thousands of vessels repeats
the same few quantities, and a unit parse costs about a millisecond."""


def _q(unit: str):
    def convert(v):
        if v is None:
            return v
        if isinstance(v, bool) or not isinstance(v, (str, int, float)):
            return to_si(v, unit)          # refused there, with its message
        key = (type(v), v, unit)
        si = _SI.get(key)
        if si is None:
            si = to_si(v, unit)
            if len(_SI) < 100_000:
                _SI[key] = si
        return si
    return BeforeValidator(convert)


Length = Annotated[float, _q("m")]
Area_ = Annotated[float, _q("m^2")]
Time = Annotated[float, _q("s")]
Pressure_ = Annotated[float, _q("Pa")]
Density = Annotated[float, _q("kg/m^3")]
Viscosity = Annotated[float, _q("Pa*s")]
Beta = Annotated[float, _q("Pa/m")]
Angle = Annotated[float, _q("degree")]


class Strict(BaseModel):
    # defer_build: the validators are built on the first cosim-format file, not at import (an
    # openBF file never needs them)
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True,
                              defer_build=True)


class BloodSpec(Strict):
    rho: Density = 1060.0
    mu: Viscosity = 0.004
    profile_order: float = Field(9.0, gt=0)
    friction: Optional[Annotated[float, _q("m^2/s")]] = None


class VesselSpec(Strict):
    name: str = Field(min_length=1)
    start: Optional[Union[str, int]] = Field(None, alias="from")
    end: Optional[Union[str, int]] = Field(None, alias="to")
    law: Literal["artery", "vein"] = "artery"
    length: Length
    dx: Length
    radius: Optional[Length] = None
    radius_in: Optional[Length] = None
    radius_out: Optional[Length] = None
    A0: Optional[Area_] = None
    beta: Optional[Beta] = None
    E: Optional[Pressure_] = None
    h0: Optional[Length] = None
    K: Optional[Pressure_] = None
    P0: Pressure_ = 0.0
    inclination: Angle = 0.0
    profile_order: Optional[float] = Field(None, gt=0)


class TableWaveform(Strict):
    table: str
    unit: Optional[str] = None
    time_unit: str = "s"


class GaussianWaveform(Strict):
    gaussian: "GaussianParams"


class GaussianParams(Strict):
    amplitude: Union[float, str]
    center: Time
    width: Annotated[Time, Field(gt=0, description="standard deviation sigma [s]")]
    baseline: Union[float, str] = 0.0


GaussianWaveform.model_rebuild()


class PaperCycleParams(Strict):
    period: Time
    peak: Union[float, str]
    lowest: Union[float, str] = 0.0


class PaperCycleWaveform(Strict):
    """The paper's cardiac-cycle shape (section "Algorithm on liver parameters"): zero until
    0.15 T, linear rise to ``peak`` at 0.25 T, linear fall to ``lowest`` at 0.42 T, back to zero
    at 0.45 T, zero to the end of the cycle."""
    paper_cycle: PaperCycleParams


WaveformSpec = Union[float, str, TableWaveform, GaussianWaveform, PaperCycleWaveform]


class _EndBase(Strict):
    pass


def _end_field(key: end_kinds.Key):
    """The pydantic (annotation, default) of one key of an end condition."""
    if key.kind == "waveform":
        ann = WaveformSpec
    elif key.kind == "quantity":
        ann = Annotated[float, _q(key.unit)]
    elif key.kind == "text":
        ann = str
    elif key.kind == "choice":
        ann = Literal[key.choices]
    else:
        raise ValueError(f"end kind key {key.name!r}: unknown kind {key.kind!r}")
    if key.required:
        return ann, ...
    if key.default is None:
        return Optional[ann], None
    return ann, key.default


def end_spec_class(record: end_kinds.EndKind) -> type:
    """The schema of one end kind: ``type`` (its name) and its keys, in the record's order."""
    fields = {"type": (Literal[record.name], ...)}
    fields.update({k.name: _end_field(k) for k in record.keys})
    cls = create_model(record.name.capitalize() + "End", __base__=_EndBase,
                       __module__=__name__, **fields)
    cls.__doc__ = f"``type: {record.name}``: {record.meaning}"
    return cls


def end_specs(records=None) -> dict:
    """{type: schema class} of the kinds a scenario may name (all records by default)."""
    return {r.name: end_spec_class(r) for r in end_kinds.scenario_kinds(records)}


END_SPECS = end_specs()
"""{type: schema class} of every scenario end kind."""


def end_spec(specs: dict):
    """The discriminated union of the end classes ``specs``."""
    return Annotated[Union[tuple(specs.values())], Field(discriminator="type")]


ComponentEnd = END_SPECS["component"]
"""A vessel end joined to a component (an FMU) through its flow and pressure variables; for
cosim's own models both default to the model's port."""


class LinkSpec(Strict):
    """An input taken from another component's output: ``{from: <component>.<output>}``."""
    source: str = Field(alias="from", pattern=r"^[^.]+\.[^.]+$")


ComponentInput = Union[bool, int, float, str, TableWaveform, GaussianWaveform, PaperCycleWaveform,
                       LinkSpec]   # bool and int first: constants of non-Real FMU inputs


class ComponentSpec(Strict):
    """A 0-D component: ``fmu`` is one of cosim's model names (``Cosim.Organs.Liver``, from
    ``fmus/``) or the path of any FMI 2.0/3.0 co-simulation FMU, relative to the scenario file."""
    fmu: str = Field(min_length=1)
    fmi: Literal["2.0", "3.0"] = "2.0"
    parameter_set: Optional[str] = None
    parameters: dict[str, Union[float, str]] = {}
    inputs: dict[str, ComponentInput] = {}


class NumericsSpec(Strict):
    order: Literal[1, 2] = 2
    limiter: Literal["minmod", "mc"] = "mc"
    cfl: Optional[float] = Field(None, gt=0, le=1)
    dt: Optional[Annotated[Time, Field(gt=0)]] = None
    interface: Literal["implicit", "lagged"] = "implicit"
    terminals: Literal["fmu", "native"] = "fmu"
    threads: Union[Literal["auto"], Annotated[int, Field(ge=1)]] = "auto"


class ProbeSpec(Strict):
    name: str = Field(min_length=1)
    vessel: Optional[str] = None
    x: Length


class PeriodicSpec(Strict):
    tolerance: float = Field(1e-3, gt=0)
    max_cycles: int = Field(30, ge=2)


class RunSpec(Strict):
    initial_state: Literal["mean_flow", "rest"] = "mean_flow"
    period: Optional[Annotated[Time, Field(gt=0)]] = None
    t_end: Optional[Annotated[Time, Field(gt=0)]] = None
    cycles: Optional[int] = Field(None, ge=1)
    periodic: Optional[PeriodicSpec] = None
    sample_interval: Annotated[Time, Field(gt=0)] = 1e-3
    no_limits: bool = False


class OutputSpec(Strict):
    plots: bool = True


def scenario_spec(specs: dict) -> type:
    """The schema of a whole scenario file whose ends are the classes ``specs``."""
    ends = end_spec(specs)

    class ScenarioSpec(Strict):
        name: str = Field(min_length=1)
        description: str = ""
        blood: BloodSpec = BloodSpec()
        vessels: list[VesselSpec] = Field(min_length=1)
        inlet: Optional[ends] = None
        outlet: Optional[ends] = None
        nodes: Optional[dict[Union[str, int], ends]] = None
        components: dict[str, ComponentSpec] = {}
        numerics: NumericsSpec = NumericsSpec()
        probes: list[ProbeSpec] = []
        run: RunSpec
        output: OutputSpec = OutputSpec()
    return ScenarioSpec


ScenarioSpec = scenario_spec(END_SPECS)
"""The schema of a scenario file."""
