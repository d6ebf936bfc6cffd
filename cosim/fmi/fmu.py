"""An FMU as a co-simulation component: checked, loaded by fmpy, stepped by the compiled loop.

:class:`FMUComponent` reads and checks an FMI 2.0 or 3.0 co-simulation FMU *before* anything
runs (file, archive paths, model description, a binary for this platform, capability flags,
the variables a scenario names, their causality, type and declared units), keeps the
parameters (SI values converted to the FMU's declared units), and instantiates the FMU once.
Between runs the instance is reset and initialized again (:meth:`FMUComponent.start`), never
extracted again: a cohort runs thousands of simulations with the same instances.

The file checks are those of :mod:`cosim.fmi.archive`; the instance is a
:class:`cosim.fmi.instance.FMUInstance` (instantiate, initialize, reset, log messages, FMU
state for chunk redos, through fmpy). The compiled master loop (:mod:`cosim.numerics.ports`)
calls the FMU's own C functions through the addresses from :meth:`FMUComponent.addresses`.
"""

from __future__ import annotations

import math
import weakref
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from cosim.core.errors import InputError
from cosim.core.units import registry
from cosim.fmi import archive
from cosim.fmi.functions import C_NAMES, FN_DERIV, version_code
from cosim.fmi.instance import FMUError, FMUInstance


@dataclass(frozen=True)
class Variable:
    """What cosim needs to know of one FMU variable."""

    name: str
    vr: int
    causality: str
    variability: str
    type: str
    unit: str | None        # the FMU's unit name
    si_factor: float        # value in the FMU's unit * si_factor = SI value
    si_offset: float
    dimension: tuple | None  # exponents of kg, m, s, A, K, mol, cd (None: unknown)
    start: object           # float for real variables; int, bool or str for the others
    nominal: float | None
    min: float | None = None
    max: float | None = None


class FMUComponent:
    """One FMU placed in a run under a name (``name``), with its parameters.

    Args:
        path: the ``.fmu`` file.
        name: the component's name in the scenario (used in every message).
        parameters: ``{variable: value}``; a value is an SI number, or a string with a unit
            (``"1.2 mmHg*s/ml"``) that is checked against the FMU's declared unit.
        source: the file that placed the component (for messages).
    """

    def __init__(self, path: str | Path, name: str, parameters: Mapping[str, object] | None = None,
                 *, source: str | None = None):
        self.path = Path(path)
        self.name = name
        self.source = source or str(self.path)
        self._check_archive()
        self._read_description()
        self.parameters: dict[str, float] = {}
        for key, value in (parameters or {}).items():
            self.set_parameter(key, value, key=f"components.{name}.parameters.{key}")
        self.instance = None
        self.messages: list[str] = []

    # -- checks before anything runs ----------------------------------------------------
    def _err(self, what, key=None, value=None, allowed=None):
        return InputError(f"FMU {self.path.name} (component {self.name!r}): {what}",
                          source=self.source, key=key, value=value, allowed=allowed)

    def _check_archive(self):
        self._names, self._xml = archive.check_archive(self.path, self._err)

    def _read_description(self):
        md = archive.read_description(self.path, self._err)
        self.md = md
        self.version = version_code(md.fmiVersion)
        self.model_name = md.modelName
        self.identifier = md.coSimulation.modelIdentifier
        archive.check_binary(self._names, md.fmiVersion, self.identifier, self._err)
        caps = archive.capabilities(self._xml, md.fmiVersion)
        self.can_state = caps.can_state
        self.has_derivatives = caps.has_derivatives
        self.variable_step = caps.variable_step
        self.once_per_process = caps.once_per_process
        arrays = [v.name for v in md.modelVariables if getattr(v, "dimensions", None)
                  and v.causality in ("input", "output")]
        if arrays:
            raise self._err("array inputs or outputs (FMI 3.0 <Dimension>) are not supported: "
                            + ", ".join(arrays[:5]) + (" ..." if len(arrays) > 5 else ""),
                            allowed="an FMU whose inputs and outputs are scalars")
        units = {u.name: u.baseUnit for u in md.unitDefinitions}
        self.variables: dict[str, Variable] = {}
        self._arrays = {v.name for v in md.modelVariables if getattr(v, "dimensions", None)}
        self._items = {}
        self._max_size = {}       # FMI 3.0 <Binary maxSize=...> (fmpy does not read it)
        for b in ET.fromstring(self._xml).iter("Binary"):
            if b.get("name") and (b.get("maxSize") or "").isdigit():
                self._max_size[b.get("name")] = int(b.get("maxSize"))
        for v in md.modelVariables:
            if v.type == "Enumeration" and v.declaredType is not None:
                self._items[v.name] = {i.name: int(i.value) for i in v.declaredType.items}
            unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
            base = units.get(unit) if unit else None
            factor, offset, dim = 1.0, 0.0, None
            if base is not None:
                factor, offset = base.factor, base.offset
                dim = _dimension(base)
            elif unit:
                dim = _pint_dimension(unit)
            self.variables[v.name] = Variable(
                v.name, int(v.valueReference), v.causality, v.variability, v.type, unit, factor,
                offset, dim, _start(v), _float(getattr(v, "nominal", None)),
                _float(getattr(v, "min", None)), _float(getattr(v, "max", None)))

    def variable(self, name: str, *, causality: str | tuple, key: str,
                 real: bool = True) -> Variable:
        """The named variable, checked: it exists, is a scalar, has this causality and (with
        ``real``) is real-valued."""
        v = self.variables.get(name)
        if v is None:
            have = ", ".join(sorted(n for n, x in self.variables.items()
                                    if x.causality in (causality if isinstance(causality, tuple)
                                                       else (causality,))))
            raise self._err(f"no variable named {name!r}", key=key, value=name,
                            allowed=f"the FMU's {causality} variables: {have or 'none'}")
        wanted = causality if isinstance(causality, tuple) else (causality,)
        if v.causality not in wanted:
            raise self._err(f"variable {name!r} has causality {v.causality!r}", key=key,
                            value=name, allowed=f"a variable of causality {' or '.join(wanted)}")
        if name in self._arrays:
            raise self._err(f"variable {name!r} is an array (FMI 3.0 <Dimension>)", key=key,
                            value=name, allowed="a scalar variable")
        if real and v.type not in ("Real", "Float64"):
            raise self._err(f"variable {name!r} is of type {v.type}", key=key, value=name,
                            allowed="a Real (FMI 2.0) or Float64 (FMI 3.0) variable")
        return v

    def typed_constant(self, v: Variable, value, key: str):
        """A constant for a non-real variable ``v``, checked against its type: an integer in the
        type's range (and the variable's min/max) for Integer and Int8...UInt64, ``true`` or
        ``false`` for Boolean, an item name or value of its type for Enumeration, text for
        String, a number for Float32, bytes or their hex digits for Binary
        (:meth:`_binary`). Returns the value as fmpy sets it."""
        t = v.type
        if t in _INT_RANGE or t == "Enumeration":
            items = self._items.get(v.name, {})
            if t == "Enumeration" and isinstance(value, str) and value in items:
                value = items[value]
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            if not isinstance(value, int) or isinstance(value, bool):
                allowed = (f"one of {', '.join(f'{n} ({k})' for n, k in items.items())}"
                           if t == "Enumeration" else f"an integer ({t})")
                raise self._err(f"variable {v.name!r} is of type {t}", key=key, value=value,
                                allowed=allowed)
            if t == "Enumeration":
                if items and value not in items.values():
                    raise self._err(f"{value} is not an item of the enumeration of "
                                    f"{v.name!r}", key=key, value=value,
                                    allowed=", ".join(f"{n} ({k})" for n, k in items.items()))
                return value
            lo, hi = _INT_RANGE[t]
            if v.min is not None:
                lo = max(lo, v.min)
            if v.max is not None:
                hi = min(hi, v.max)
            if not lo <= value <= hi:
                raise self._err(f"value out of range for {v.name!r} ({t})", key=key,
                                value=value, allowed=f"{lo:.0f} .. {hi:.0f}")
            return value
        if t == "Boolean":
            if not isinstance(value, bool):
                raise self._err(f"variable {v.name!r} is of type Boolean", key=key,
                                value=value, allowed="true or false")
            return value
        if t == "String":
            if not isinstance(value, str):
                raise self._err(f"variable {v.name!r} is of type String", key=key,
                                value=value, allowed="a text")
            return value
        if t == "Float32":
            return self.to_fmu_unit(v, value, key)
        if t == "Binary":
            return self._binary(v, value, key)
        raise self._err(f"variable {v.name!r} is of type {t}, which cosim cannot set",
                        key=key, value=value,
                        allowed="inputs of type Real/Float64, Float32, Integer (Int8...UInt64), "
                                "Boolean, Enumeration, String or Binary")

    def _binary(self, v: Variable, value, key: str) -> bytes:
        """An FMI 3.0 Binary constant: bytes, or their hex digits as FMI writes a Binary start
        value (``"666f6f"`` is ``b"foo"``; ``0x`` before them is allowed), at most the
        variable's ``maxSize`` bytes."""
        allowed = ("bytes as hex digits, two per byte, quoted in a scenario file (e.g. "
                   "'666f6f' for the 3 bytes 'foo')")
        if isinstance(value, (bytes, bytearray)):
            data = bytes(value)
        elif isinstance(value, str):
            digits = value.strip()
            digits = digits[2:] if digits[:2].lower() == "0x" else digits
            try:
                data = bytes.fromhex(digits)
            except ValueError:
                raise self._err(f"variable {v.name!r} is of type Binary and this is not hex "
                                "digits", key=key, value=value, allowed=allowed) from None
        else:
            raise self._err(f"variable {v.name!r} is of type Binary", key=key, value=value,
                            allowed=allowed)
        limit = self._max_size.get(v.name)
        if limit is not None and len(data) > limit:
            raise self._err(f"{len(data)} bytes is more than {v.name!r} takes (maxSize "
                            f"{limit})", key=key, value=value, allowed=f"at most {limit} bytes")
        return data

    def check_quantity(self, v: Variable, dimension: str, key: str):
        """Check that a port variable's declared unit has the expected dimension
        (``"[pressure]"``, ``"[flow]"`` or ``"[volume]"``); FMUs without units are accepted as
        SI."""
        want = {"[pressure]": PRESSURE, "[flow]": VOLUME_FLOW, "[volume]": VOLUME}[dimension]
        if v.dimension is not None and v.dimension != want:
            raise self._err(f"variable {v.name!r} has unit {v.unit!r}, not a "
                            f"{dimension.strip('[]')}", key=key, value=v.name,
                            allowed={"[pressure]": "a pressure (Pa)",
                                     "[flow]": "a volume flow (m3/s)",
                                     "[volume]": "a volume (m3)"}[dimension])
        if v.variability != "continuous":
            raise self._err(f"variable {v.name!r} has variability {v.variability!r}", key=key,
                            value=v.name, allowed="a continuous variable")

    def set_parameter(self, name: str, value, *, key: str):
        """Set a parameter by name, before the start; ``value`` SI or a string with a unit."""
        v = self.variable(name, causality=("parameter", "structuralParameter"), key=key)
        self.parameters[name] = self.to_fmu_unit(v, value, key)

    def to_fmu_unit(self, v: Variable, value, key: str) -> float:
        """A scenario value (SI number or string with a unit) in the FMU's unit of ``v``."""
        if isinstance(value, str):
            ureg = registry()
            try:
                q = ureg.Quantity(value.strip())
            except Exception:
                raise self._err("cannot read this quantity", key=key, value=value) from None
            if not isinstance(q, ureg.Quantity) or q.dimensionless:
                si = float(q.magnitude if isinstance(q, ureg.Quantity) else q)
            else:
                if v.dimension is None:
                    raise self._err(f"variable {v.name!r} declares no unit, so a value with a "
                                    "unit cannot be checked", key=key, value=value,
                                    allowed="a plain number in the FMU's own unit")
                if _exponents(q.dimensionality) != v.dimension:
                    raise self._err(f"wrong unit for {v.name!r} (declared unit {v.unit!r})",
                                    key=key, value=value,
                                    allowed=f"a quantity convertible to {v.unit}")
                si = float(q.to_base_units().magnitude)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            si = float(value)
        else:
            raise self._err("expected a number or a quantity with a unit", key=key, value=value)
        if not math.isfinite(si):
            raise self._err("value is not finite", key=key, value=value)
        return (si - v.si_offset) / v.si_factor

    # -- life cycle --------------------------------------------------------------------
    def start(self, t0: float, inputs: Mapping[str, float], parameters: Mapping[str, float] = ()):
        """Instantiate (first run) or reset (later runs), set the parameters (and the extra
        ``parameters``, e.g. initial states from the warm start) and the inputs, initialize."""
        pars = {**self.parameters, **dict(parameters)}
        try:
            if self.instance is None:
                self.instance = FMUInstance(self.path, pars, inputs, start_time=t0,
                                            instance_name=self.name, validate=False,
                                            logging=True)
                self.messages = self.instance.messages
                # free the instance and remove its extracted files when this component goes,
                # or at the latest when the process exits
                weakref.finalize(self, self.instance.close)
            else:
                self.instance.reset(pars, inputs, t0)
        except FMUError as err:
            raise self._err(f"initialization failed: {err}") from None

    def addresses(self) -> tuple[int, np.ndarray, int]:
        """(FMI version code, function addresses in the order of the slots of
        :mod:`cosim.fmi.functions`, instance pointer) for the compiled loop."""
        fn = self.instance.function_addresses()
        for k, name in enumerate(C_NAMES[self.version]):
            if fn[k] == 0 and not (k == FN_DERIV and not self.has_derivatives):
                raise self._err(f"the binary does not export {name}")
        return self.version, fn, self.instance.address

    def get(self, name: str) -> float:
        return float(self.instance.get(name)[0])

    def log_tail(self, n: int = 5) -> str:
        """The FMU's last log messages, for error reports."""
        tail = [m for m in self.messages[-n:] if m]
        return "; ".join(tail) if tail else "no message from the FMU"

    def close(self):
        if self.instance is not None:
            self.instance.close()
            self.instance = None

    def __repr__(self):
        return f"FMUComponent({self.name!r}, {self.model_name}, {self.path.name})"


_INT_RANGE = {"Integer": (-2**31, 2**31 - 1), "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1),
              "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1),
              "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1),
              "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1)}
"""Value ranges of FMI's integer types (FMI 2.0 Integer: a C int)."""


def _start(v):
    """The start value: a float for real variables, as fmpy reads it for the others."""
    if v.type in ("Real", "Float64", "Float32"):
        return _float(v.start)
    if v.start is None:
        return None
    if v.type == "Boolean":
        return str(v.start).lower() in ("true", "1")
    if v.type == "String":
        return str(v.start)
    if v.type == "Binary":
        try:
            return bytes.fromhex(str(v.start))
        except ValueError:
            return None
    try:
        return int(v.start)
    except (TypeError, ValueError):
        return None


def _float(x):
    try:
        return None if x is None else float(x)
    except (TypeError, ValueError):
        return None


BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd")
"""The SI base units, in the order of a dimension's exponents (FMI's ``<BaseUnit>`` attributes)."""
_PINT_BASE = ("[mass]", "[length]", "[time]", "[current]", "[temperature]", "[substance]",
              "[luminosity]")
PRESSURE = (1, -1, -2, 0, 0, 0, 0)
"""The dimension of Pa = kg m^-1 s^-2."""
VOLUME_FLOW = (0, 3, -1, 0, 0, 0, 0)
"""The dimension of m^3/s."""
VOLUME = (0, 3, 0, 0, 0, 0, 0)
"""The dimension of m^3."""


def _dimension(base) -> tuple:
    """The dimension of an FMI ``<BaseUnit>``: its exponents of the SI base units (read from
    the model description, no unit library needed)."""
    return tuple(getattr(base, k, 0) or 0 for k in BASE_UNITS)


def _exponents(dimensionality) -> tuple:
    """A pint dimensionality (``{"[length]": 1, "[time]": -1}``) as SI base-unit exponents."""
    return tuple(dimensionality.get(d, 0) for d in _PINT_BASE)


def _pint_dimension(unit: str) -> tuple | None:
    """The dimension of a unit name the FMU does not define (pint reads it; None: unknown)."""
    try:
        return _exponents(registry().Quantity(1.0, unit.replace(".", "*")).dimensionality)
    except Exception:
        return None


def dimension_of(unit: str) -> tuple:
    """The dimension of a unit in pint's syntax (``"m^3/s"``)."""
    return _exponents(registry().Quantity(1.0, unit).dimensionality)
