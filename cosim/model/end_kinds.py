"""One record per kind of vessel-end condition: the one list the rest derives from.

A record (:class:`EndKind`) says, for one kind: its scenario ``type`` (``name``), the kernel
code(s) of :mod:`cosim.numerics.codes` its condition carries, its scenario keys with their SI
units and defaults (:class:`Key`), the condition it builds
(:mod:`cosim.model.boundary_conditions`), its warm-start rule (how the end enters the
mean-flow steady state, :mod:`cosim.solve.initial_state`) and its line in the format
reference. From :data:`RECORDS` derive

* the scenario schema: one pydantic class per kind with a ``type`` (``cosim.io.schema``);
* the warm start, which looks the rule up by the condition's kernel code (:func:`by_code`);
* the table of ``docs/scenario-format.md`` (:func:`docs_table`, checked by
  ``tests/docs/test_end_kinds_table.py``).

The compiled solve of each code stays in :mod:`cosim.numerics.ends` (the lowest layer numba
compiles). ``docs/architecture.md`` shows a new kind added in three files.

**Warm-start rules.** In the steady state under the mean inflow every end is one of
(:class:`Steady`): a flow ``Q`` [m^3/s] (positive in +x) through the end; a fixed node pressure
``p`` [Pa]; a resistance ``R`` [Pa s/m^3] to a pressure ``P_ref`` [Pa] (``p = P_ref + R q``,
``q`` out of the network); or nothing (no flow, no pressure: a closed or fully reflecting end).
``start(p, state)`` then sets the end's own initial state from its node pressure ``p`` (the
capacitor of an RCR, the initial parameters of a component). A rule returns None when the
steady state cannot be taken (a waveform without a period, a component cosim does not know, a
periodic pair of ends): the run starts at rest.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cached_property
from typing import Callable, Optional

import numpy as np

from cosim.core.errors import InputError
from cosim.model import boundary_conditions as bc
from cosim.model.components.records import steady_state
from cosim.numerics import codes

REQUIRED = object()
"""The default of a key the scenario must give."""


@dataclass(frozen=True)
class Key:
    """One scenario key of an end condition.

    ``kind``: ``"quantity"`` (a number or a quantity string, converted to ``unit``, SI in pint's
    syntax), ``"waveform"`` (a constant, table, gaussian or paper cycle in ``unit``), ``"text"``
    (a name) or ``"choice"`` (one of ``choices``). ``default``: :data:`REQUIRED`, a value, or
    None (optional; ``default_doc`` then says what it means). For a kind whose condition is
    made from its record (:class:`KeyedEnd`): ``slot``, the key's place in the kernel's
    parameter row (``codes.PAR_*``), and ``check``: ``"positive"``, ``"nonnegative"`` or
    ``"finite"``."""

    name: str
    kind: str = "quantity"
    unit: str = ""
    default: object = REQUIRED
    default_doc: Optional[str] = None
    choices: tuple = ()
    slot: Optional[int] = None
    check: str = "finite"

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


class Site:
    """What a warm-start rule may read of the vessel end: the tube law of its end cell
    (``law``, one cell, made on first use), the blood density ``rho`` [kg/m^3] and the end
    cell's reference pressure ``P0`` [Pa]."""

    def __init__(self, vessel_law, cell: int, rho: float):
        self._vessel_law, self._cell, self.rho = vessel_law, cell, rho

    @cached_property
    def law(self):
        return self._vessel_law.resampled([self._cell])

    @property
    def P0(self) -> float:
        return float(self._vessel_law.P0[self._cell])


@dataclass(frozen=True)
class Steady:
    """An end in the mean-flow steady state (module docstring): at most one of ``Q`` [m^3/s,
    +x], ``p`` [Pa], ``R`` [Pa s/m^3] (to ``P_ref`` [Pa]); ``start(p, state)`` sets the end's
    own initial state (``state``: its row of the solver's end states) from its node
    pressure ``p``."""

    Q: Optional[float] = None
    p: Optional[float] = None
    R: Optional[float] = None
    P_ref: float = 0.0
    start: Optional[Callable] = None


@dataclass(frozen=True)
class EndKind:
    """One kind of vessel-end condition (module docstring).

    ``codes``: the kernel codes its conditions carry (a code belongs to one record);
    ``condition``: builds the :class:`~cosim.model.boundary_conditions.EndCondition` from the
    keys' SI values, by keyword (a ``waveform`` key: the waveform), or None: a
    :class:`KeyedEnd` made from the record (its keys' ``slot``); ``joined``: the end is joined
    to a component (the scenario builds its port); ``steady(cond, site, period)``: the warm-start
    rule (-> :class:`Steady` or None); ``meaning``: its doc line; ``keys_doc``: the docs' keys
    column, when the one made from ``keys`` does not say enough; ``scenario``: False for kinds
    that only openBF files or the Python API make (no scenario ``type``)."""

    name: str
    codes: tuple
    keys: tuple
    condition: Optional[Callable]
    steady: Callable
    meaning: str
    keys_doc: Optional[str] = None
    scenario: bool = True
    joined: bool = False

    def make(self, *args, **values):
        """The condition: ``condition(*args, **values)``, or a :class:`KeyedEnd` of ``values``."""
        if self.condition is not None:
            return self.condition(*args, **values)
        return KeyedEnd(self, **values)

    def keys_text(self) -> str:
        """The docs' keys column: ``keys_doc``, or the keys with their units and defaults
        (consecutive required keys of one unit share it: `` `R_p`, `R_d` [Pa s/m^3] ``)."""
        if self.keys_doc is not None:
            return self.keys_doc
        parts: list[list] = []
        for k in self.keys:
            unit = k.unit.replace("*", " ")
            if k.kind == "waveform":
                parts.append([[k.name], f"waveform [{unit}]", None])
                continue
            default = None if k.required else (
                k.default_doc if k.default_doc is not None else f"{k.default:g}")
            last = parts[-1] if parts else None
            if (k.required and last is not None and last[2] is None and last[1] == f"[{unit}]"):
                last[0].append(k.name)
            else:
                parts.append([[k.name], f"[{unit}]", default])
        out = []
        for names, unit, default in parts:
            text = ", ".join(f"`{n}`" for n in names)
            text += f": {unit}" if unit.startswith("waveform") else f" {unit}"
            out.append(text + (f" = {default}" if default is not None else ""))
        return ", ".join(out)

    def doc_row(self) -> str:
        """The kind's row in the table of ``docs/scenario-format.md``."""
        keys = self.keys_text()
        return f"| `{self.name}` | {keys}{' ' if keys else ''}| {self.meaning} |"


class KeyedEnd(bc.EndCondition):
    """A native end condition made from its record alone: the kernel code ``record.codes[0]``
    and each key's SI value (checked as its ``check`` says) in its ``slot`` of the kernel's
    parameter row; the values are also attributes by key name (``cond.Z``), for the
    warm-start rule."""

    def __init__(self, record: EndKind, **values):
        self.record, self.kind = record, record.codes[0]
        unknown = set(values) - {k.name for k in record.keys}
        if unknown:
            raise InputError(f"{record.name}: unknown key(s) {', '.join(sorted(unknown))}",
                             key=sorted(unknown)[0],
                             allowed=", ".join(k.name for k in record.keys))
        self.values = {}
        for k in record.keys:
            v = values.get(k.name, k.default)
            if v is REQUIRED:
                raise InputError(f"{record.name} needs {k.name}", key=k.name,
                                 allowed=f"a number [{k.unit}]")
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            if ok and k.check == "positive":
                ok, want = v > 0, f"> 0 [{k.unit}]"
            elif ok and k.check == "nonnegative":
                ok, want = v >= 0, f">= 0 [{k.unit}]"
            else:
                want = f"a finite number [{k.unit}]"
            if not ok:
                raise InputError(f"{record.name} {k.name} must be {want.split(' [')[0]}",
                                 key=k.name, value=v, allowed=want)
            self.values[k.name] = float(v)
            setattr(self, k.name, float(v))

    def parameters(self) -> np.ndarray:
        p = np.zeros(4)
        for k in self.record.keys:
            if k.slot is not None:
                p[k.slot] = self.values[k.name]
        return p

    def describe(self) -> str:
        return (f"{self.record.name}("
                + ", ".join(f"{k.name}={self.values[k.name]:.4g}" for k in self.record.keys)
                + ")")


# ---- the warm-start rules -----------------------------------------------------------------

def _mean_flow(cond, site, period):
    q = bc.mean_of(cond.waveform, period)
    return None if q is None else Steady(Q=q)


def _mean_velocity(cond, site, period):
    u = bc.mean_of(cond.waveform, period)
    return None if u is None else Steady(Q=u * float(site.law.A0[0]))


def _mean_pressure(cond, site, period):
    p = bc.mean_of(cond.waveform, period)
    return None if p is None else Steady(p=p)


def _mean_area(cond, site, period):
    a = bc.mean_of(cond.waveform, period)
    return None if a is None else Steady(p=float(site.law.pressure([a])[0]))


def _impedance(site) -> float:
    """The characteristic impedance ``rho c0 / A0`` [Pa s/m^3] of the end cell."""
    return site.rho * float(site.law.wave_speed(site.law.A0, site.rho)[0]) / float(site.law.A0[0])


def _absorbing(cond, site, period):
    return Steady(R=_impedance(site), P_ref=site.P0)


def _reflecting(cond, site, period):
    rt = cond.R_t
    if rt >= 1.0:
        return Steady()                 # a closed end: no flow
    return Steady(R=_impedance(site) * ((1 + rt) / (1 - rt)), P_ref=site.P0)


def _resistance(cond, site, period):
    return Steady(R=cond.R, P_ref=cond.P_out)


def _rcr(cond, site, period):
    """``R_p + R_d`` to ``P_out``; the capacitor at its mean pressure ``P_out + q R_d``."""
    def start(p, state):
        q = (p - cond.P_out) / (cond.R_p + cond.R_d)
        state[codes.ST_PC] = cond.P_out + q * cond.R_d
    return Steady(R=cond.R_p + cond.R_d, P_ref=cond.P_out, start=start)


def _component(cond, site, period):
    """The port's model record (:func:`cosim.model.components.records.steady_state`)."""
    model = steady_state(cond, period)
    if model is None:
        return None
    R, p_ref, initial = model

    def start(p, state):
        cond.component.initial_parameters.update(initial(p, (p - p_ref) / R))
    return Steady(R=R, P_ref=p_ref, start=start)


def _unavailable(cond, site, period):
    return None


# ---- the records --------------------------------------------------------------------------

_P_OUT = Key("P_out", unit="Pa", default=0.0)

RECORDS: list[EndKind] = [
    EndKind("flow", (codes.END_FLOW,), (Key("flow", "waveform", "m^3/s"),), bc.Flow,
            _mean_flow, "prescribed Q(t)"),
    EndKind("pressure", (codes.END_PRESSURE,), (Key("pressure", "waveform", "Pa"),),
            bc.Pressure, _mean_pressure, "prescribed p(t)"),
    EndKind("area", (codes.END_AREA,), (Key("area", "waveform", "m^2"),), bc.Area,
            _mean_area, "prescribed A(t)"),
    EndKind("velocity", (codes.END_VELOCITY,), (Key("velocity", "waveform", "m/s"),),
            bc.Velocity, _mean_velocity, "prescribed u(t)"),
    EndKind("closed", (), (), bc.Closed, _mean_velocity, "u = 0"),   # a Velocity(0)
    EndKind("nonreflecting", (codes.END_NONREFLECTING,), (), bc.NonReflecting, _absorbing,
            "absorbing end: the incoming characteristic keeps its initial value"),
    EndKind("resistance", (codes.END_RESISTANCE,),
            (Key("R", unit="Pa*s/m^3"), _P_OUT), bc.Resistance, _resistance,
            "`p = P_out + R Q`"),
    EndKind("rcr", (codes.END_RCR,),
            (Key("R_p", unit="Pa*s/m^3"), Key("R_d", unit="Pa*s/m^3"), Key("C", unit="m^3/Pa"),
             _P_OUT, Key("P_C0", unit="Pa", default=None, default_doc="`P_out`")),
            bc.RCR, _rcr, "three-element Windkessel"),
    EndKind("component", (codes.END_PORT_P, codes.END_PORT_Q),
            (Key("component", "text"), Key("flow", "text", default=None),
             Key("pressure", "text", default=None),
             Key("flow_direction", "choice", default="in", choices=("in", "out")),
             Key("volume", "text", default=None)),
            None, _component, joined=True,
            meaning="the end is joined to a 0-D component (FMU), see below and "
                    "`docs/components.md`",
            keys_doc="`component`: a name under `components`; `flow`, `pressure`: its variables "
                     "(default: the port of cosim's own models); `flow_direction`: `in` "
                     "(default: the FMU's flow is positive into the component) or `out` "
                     "(positive out of it, e.g. a heart's aortic outflow); `volume`: a "
                     "pressure-input port's volume output, the FMU's integral of its port flow "
                     "(optional; `docs/components.md`)"),
    EndKind("reflection", (codes.END_REFLECTION,), (Key("R_t", unit=""),), bc.Reflection,
            _reflecting, "openBF's reflection outlet `Rt` (openBF files only)", scenario=False),
    EndKind("periodic", (codes.END_PERIODIC,), (), bc.Periodic, _unavailable,
            "the two ends of one vessel joined (Python API, verification)", scenario=False),
]
"""Every kind, in the order of the format reference."""


def scenario_kinds(records=None) -> list[EndKind]:
    """The kinds a scenario file names by ``type``."""
    return [r for r in (RECORDS if records is None else records) if r.scenario]


def by_code(code: int) -> EndKind | None:
    """The record whose conditions carry the kernel code ``code`` (None: no record)."""
    for r in RECORDS:
        if code in r.codes:
            return r
    return None


def by_name(name: str) -> EndKind | None:
    for r in RECORDS:
        if r.name == name:
            return r
    return None


@contextmanager
def registered(record: EndKind):
    """``record`` in :data:`RECORDS` for the duration of the block (a kind defined outside
    this module, e.g. by a test; its codes must be new)."""
    taken = [c for c in record.codes if by_code(c) is not None]
    if taken or by_name(record.name) is not None:
        raise ValueError(f"end kind {record.name!r}: name or code(s) {taken} already taken")
    RECORDS.append(record)
    try:
        yield record
    finally:
        RECORDS.remove(record)


def docs_table(records=None) -> str:
    """The table of end conditions of ``docs/scenario-format.md``, from the records."""
    rows = ["| `type` | keys | meaning |", "| --- | --- | --- |"]
    rows += [r.doc_row() for r in scenario_kinds(records)]
    return "\n".join(rows)
