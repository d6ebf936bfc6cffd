"""Cohort files: one row per subject of Doppler and cuff readings (format: ``docs/clinical.md``).

A cohort file is CSV. Lines starting with ``#`` are comments; a comment line
``# synthetic: true`` marks a synthetic cohort (carried into every output). The first other line
is the header: ``subject`` and columns ``<name> [<unit>]``, where the unit is any unit pint
converts to the quantity's dimension (``o.D [mm]`` and ``o.D [cm]`` are both fine; a column
without a unit is an error, except ``subject`` and ``sex``). Site columns are
``<site>.<quantity>`` with the sites of the paper's Table ``tab:names_circulation``:

=====  ===========================  =========================================
site   position                     used by
=====  ===========================  =========================================
``o``  abdominal aorta A            Algorithm 2 (inflow), cardiac output
``d``  right brachial artery        Algorithm 1 (segment d-c), cardiac output
``h``  left brachial artery         Algorithm 1 (segment h-g), cardiac output
``c``  right radial artery          Algorithm 1
``g``  left radial artery           Algorithm 1
``e``  right common carotid artery  cardiac output
``f``  left common carotid artery   cardiac output
=====  ===========================  =========================================

and the quantities ``PS`` (peak systolic velocity), ``ED`` (lowest diastolic velocity, may be
negative), ``VTI`` (velocity-time integral), ``D`` (diameter), ``Q`` (volume flow). Subject
columns: ``HR`` (heart rate), optional ``age``, ``sex`` (``F``/``M``), ``SBP``, ``DBP`` (cuff
pressures) and ``PTT_hg``, ``PTT_dc`` (pulse transit time brachial -> radial, beyond the paper).
Everything is converted to SI on reading.

Every value is checked against the range of :data:`RANGES` (physiologically possible, wide);
a bad value is reported with the subject and the column. A file-level problem (missing file,
missing required column, unknown column, a column without a unit) raises
:class:`~cosim.core.errors.InputError`; a bad row is collected in :attr:`Cohort.errors` so that the
other subjects can still run.
"""
from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from cosim.core.errors import InputError
from cosim.core.units import to_si
from cosim.io.output_folder import SAFE_RULE, safe_name

SITES = {"o": "abdominal aorta A", "d": "right brachial artery", "h": "left brachial artery",
         "c": "right radial artery", "g": "left radial artery",
         "e": "right common carotid artery", "f": "left common carotid artery"}
SITE_QUANTITIES = ("PS", "ED", "VTI", "D", "Q")

# column -> (SI unit, low, high, display unit); limits in SI, inclusive
_V = ("m/s", -1.0, 3.0, "cm/s")
RANGES: dict[str, tuple[str, float, float, str]] = {
    "HR": ("1/s", 30 / 60, 200 / 60, "1/min"),
    "age": ("year", 0.0, 120.0, "year"),
    "SBP": ("Pa", 60 * 133.322387415, 250 * 133.322387415, "mmHg"),
    "DBP": ("Pa", 30 * 133.322387415, 150 * 133.322387415, "mmHg"),
    "PTT_hg": ("s", 1e-3, 0.2, "ms"),
    "PTT_dc": ("s", 1e-3, 0.2, "ms"),
}
_DIAMETER = {"o": (8e-3, 40e-3), "d": (2e-3, 8e-3), "h": (2e-3, 8e-3), "c": (1e-3, 5e-3),
             "g": (1e-3, 5e-3), "e": (3e-3, 12e-3), "f": (3e-3, 12e-3)}
for _s in SITES:
    RANGES[f"{_s}.PS"] = ("m/s", 0.05, 3.0, "cm/s")
    RANGES[f"{_s}.ED"] = _V
    RANGES[f"{_s}.VTI"] = ("m", 0.005, 1.0, "cm")
    RANGES[f"{_s}.D"] = ("m", *_DIAMETER[_s], "mm")
    RANGES[f"{_s}.Q"] = ("m^3/s", 1e-7, 1e-3, "ml/min")

# optional readings of the physiological chain (docs/clinical.md): hepatic-artery
# and portal Doppler, carotid pulse pressure; the paper's chain ignores them
RANGES.update({
    "ha.PS": ("m/s", 0.05, 3.0, "cm/s"), "ha.MV": ("m/s", 0.01, 2.0, "cm/s"),
    "ha.RI": ("dimensionless", 0.2, 1.2, "1"), "ha.D": ("m", 1.5e-3, 9e-3, "mm"),
    "pv.MV": ("m/s", 0.02, 1.0, "cm/s"), "pv.D": ("m", 5e-3, 20e-3, "mm"),
    "e.PP": ("Pa", 10 * 133.322387415, 150 * 133.322387415, "mmHg"),
})

REQUIRED = ("HR",) + tuple(f"{s}.{q}" for s in "odhcg" for q in ("PS", "ED", "D", "Q")) + (
    "e.Q", "f.Q")
_HEADER = re.compile(r"^\s*([A-Za-z_][\w.]*)\s*(?:\[(.*)\])?\s*$")


@dataclass(frozen=True)
class Subject:
    """One subject's readings in SI units; a missing optional reading is None.

    ``values`` maps column names (``"o.PS"``, ``"HR"``, ...) to SI floats.
    """

    id: str
    values: dict
    sex: str | None = None
    row: int = 0

    def get(self, column: str, default=None):
        v = self.values.get(column)
        return default if v is None else v

    def __getitem__(self, column: str) -> float:
        v = self.values.get(column)
        if v is None:
            raise InputError(f"subject {self.id!r}: missing value", key=column,
                             allowed=_allowed(column))
        return v

    @property
    def period(self) -> float:
        """Cardiac period [s] = 1 / HR."""
        return 1.0 / self["HR"]

    def area(self, site: str) -> float:
        """Lumen area pi D^2 / 4 [m^2] at a site."""
        return math.pi * self[f"{site}.D"] ** 2 / 4.0

    @property
    def mean_pressure(self) -> float | None:
        """Mean arterial pressure DBP + (SBP - DBP)/3 [Pa], or None without cuff pressures."""
        s, d = self.values.get("SBP"), self.values.get("DBP")
        return None if s is None or d is None else d + (s - d) / 3.0


@dataclass
class Cohort:
    """The valid subjects of a file, the rows that were rejected, and the file's comments."""

    source: str
    subjects: list[Subject]
    errors: dict[str, str] = field(default_factory=dict)    # subject id -> message
    synthetic: bool = False
    comments: list[str] = field(default_factory=list)
    units: dict[str, str] = field(default_factory=dict)     # column -> unit as written

    def subject(self, sid: str) -> Subject:
        for s in self.subjects:
            if s.id == sid:
                return s
        raise KeyError(sid)


def _allowed(column: str) -> str:
    if column not in RANGES:
        return "a known column"
    unit, lo, hi, disp = RANGES[column]
    f = _scale(disp, unit)
    return f"{lo / f:.4g} .. {hi / f:.4g} {disp}"


def _scale(unit: str, si_unit: str, **kw) -> float:
    """Factor from ``unit`` to the column's internal unit (SI; ages stay in years)."""
    if si_unit == "year":
        return to_si(f"1 {unit}", "s", **kw) / to_si("1 year", "s")
    return to_si(f"1 {unit}", si_unit, **kw)


def load(path: str | Path) -> Cohort:
    """Read and validate a cohort file (see the module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise InputError("cohort file not found", source=str(path))
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the cohort file: {err}", source=str(path)) from None
    return parse(text, source=str(path))


def parse(text: str, source: str = "cohort") -> Cohort:
    comments, lines = [], []
    for ln in text.splitlines():
        (comments if ln.lstrip().startswith("#") else lines).append(ln)
    comments = [c.lstrip()[1:].strip() for c in comments]
    synthetic = any(re.match(r"synthetic\s*:\s*(true|yes)", c, re.I) for c in comments)
    rows = list(csv.reader(io.StringIO("\n".join(ln for ln in lines if ln.strip()))))
    if not rows:
        raise InputError("the cohort file has no header row", source=source,
                         allowed="a header 'subject,HR [1/min],o.PS [cm/s],...'")
    columns, scales, units = _header(rows[0], source)
    missing = [c for c in REQUIRED if c not in columns]
    if missing:
        raise InputError(f"required column {missing[0]!r} is missing", source=source,
                         key=missing[0], allowed="the columns of docs/clinical.md, e.g. "
                         f"'{missing[0]} [{RANGES[missing[0]][3]}]'")
    subjects, errors, seen = [], {}, set()
    files: dict[str, tuple[str, int]] = {"_twin": ("the twin experiment's file", 0)}
    for r, row in enumerate(rows[1:], start=2 + len(comments)):
        sid = row[0].strip() if row else ""
        if not sid:
            errors[f"row {r}"] = f"{source}: row {r}: the subject id is empty"
            continue
        if sid in seen:
            raise InputError(f"subject {sid!r} appears twice", source=source, key="subject",
                             value=sid)
        seen.add(sid)
        other = files.setdefault(safe_name(sid), (sid, r))
        if other != (sid, r):
            first = f"subject {other[0]!r} (row {other[1]})" if other[1] else other[0]
            raise InputError(f"{first} and subject {sid!r} (row {r}) would share the result "
                             f"file subjects/{safe_name(sid)}.json", source=source,
                             key="subject", value=sid,
                             allowed=f"ids that differ as file names ({SAFE_RULE})")
        try:
            subjects.append(_subject(sid, row, columns, scales, source, r))
        except InputError as err:
            errors[sid] = str(err)
    return Cohort(source, subjects, errors, synthetic, comments, units)


def _header(header, source):
    columns, scales, units = [], [], {}
    for k, cell in enumerate(header):
        m = _HEADER.match(cell)
        if not m:
            raise InputError(f"cannot read header cell {cell!r}", source=source,
                             key=f"column {k + 1}", allowed="'name [unit]'")
        name, unit = m.group(1), (m.group(2) or "").strip()
        if k == 0:
            if name != "subject":
                raise InputError("the first column must be 'subject'", source=source,
                                 key="column 1", value=cell)
            columns.append(name)
            scales.append(None)
            continue
        if name == "sex":
            columns.append(name)
            scales.append(None)
            continue
        if name not in RANGES:
            raise InputError("unknown column", source=source, key=name, value=cell,
                             allowed="subject, sex, " + ", ".join(RANGES))
        if name in columns:
            raise InputError("column appears twice", source=source, key=name)
        si_unit = RANGES[name][0]
        if not unit:
            if si_unit == "year":
                unit = "year"
            else:
                raise InputError("the column has no unit", source=source, key=name, value=cell,
                                 allowed=f"'{name} [{RANGES[name][3]}]' or another unit of "
                                         f"{si_unit}")
        scales.append(_scale(unit, si_unit, key=f"{name} [{unit}]", source=source))
        columns.append(name)
        units[name] = unit
    return columns, scales, units


def _subject(sid, row, columns, scales, source, r) -> Subject:
    if len(row) != len(columns):
        raise InputError(f"subject {sid!r}: row {r} has {len(row)} cells for {len(columns)} "
                         "columns", source=source)
    values, sex = {}, None
    for name, scale, cell in zip(columns[1:], scales[1:], row[1:]):
        cell = cell.strip()
        if name == "sex":
            if cell and cell.upper() not in ("F", "M"):
                raise InputError(f"subject {sid!r}: unknown sex", source=source, key="sex",
                                 value=cell, allowed="F, M or empty")
            sex = cell.upper() or None
            continue
        if not cell:
            if name in REQUIRED:
                raise InputError(f"subject {sid!r}: missing value", source=source, key=name,
                                 allowed=_allowed(name))
            values[name] = None
            continue
        try:
            v = float(cell) * scale
        except ValueError:
            raise InputError(f"subject {sid!r}: not a number", source=source, key=name,
                             value=cell, allowed=_allowed(name)) from None
        _, lo, hi, _ = RANGES[name]
        if not (math.isfinite(v) and lo <= v <= hi):
            raise InputError(f"subject {sid!r}: value out of range", source=source, key=name,
                             value=cell, allowed=_allowed(name))
        values[name] = v
    for s in SITES:
        ps, ed = values.get(f"{s}.PS"), values.get(f"{s}.ED")
        if ps is not None and ed is not None and ed >= ps:
            raise InputError(f"subject {sid!r}: ED is not below PS at site {s} "
                             f"({SITES[s]})", source=source, key=f"{s}.ED",
                             value=row[columns.index(f"{s}.ED")],
                             allowed=f"ED < PS = {row[columns.index(f'{s}.PS')]}")
    if values.get("SBP") is not None and values.get("DBP") is not None \
            and values["DBP"] >= values["SBP"]:
        raise InputError(f"subject {sid!r}: DBP is not below SBP", source=source, key="DBP",
                         value=row[columns.index("DBP")], allowed="DBP < SBP")
    return Subject(sid, values, sex, r)


def columns_with_units() -> list[tuple[str, str]]:
    """(column, display unit) in the canonical order of a cohort file."""
    out = [("age", "year"), ("HR", "1/min"), ("SBP", "mmHg"), ("DBP", "mmHg")]
    for s in "odhcgef":
        out += [(f"{s}.{q}", RANGES[f"{s}.{q}"][3]) for q in SITE_QUANTITIES]
    out += [("PTT_hg", "ms"), ("PTT_dc", "ms")]
    return out
