"""openBF network files (YAML), read unchanged and run with cosim.

The format is that of openBF's ``models/`` (INSIGNEO/openBF, Apache-2.0). What each key means
here, and where cosim departs from openBF:

* ``blood: rho [kg/m^3], mu [Pa s]``.
* ``solver: Ccfl`` (target Courant number; cosim's is measured with ``|u| + sqrt(2) c``, openBF's
  with ``|u| + c``, and is capped at 0.9), ``cycles`` (the most
  cycles to run), ``convergence_tolerance`` (openBF's criterion: the largest RMS over a cycle of
  the change of mid-length pressure, in mmHg), ``jump`` (openBF's samples per cycle; cosim samples
  1000 per cycle).
* ``inlet_file`` (default ``<project_name>_inlet.dat``): two columns ``t [s], Q [m^3/s]``, one
  period ``T = t_last``, linearly interpolated and repeated; it drives the free start node of the
  vessel(s) that no other vessel feeds.
* vessel keys: ``label``, ``sn``, ``tn``, ``L`` [m], ``E`` [Pa], ``R0`` or ``Rp`` and ``Rd`` [m]
  (radius at the start and the end; cosim tapers linearly in radius from ``Rp`` to ``Rd``, which
  is what openBF's documentation says; openBF's code reaches only ``Rp + (Rd - Rp) dx/(M - 1)``),
  ``h0`` [m] (default: ``R0 (0.2802 e^(-505.3 R0) + 0.1324 e^(-11.14 R0))``, per cell),
  ``M`` (cells: ``max(M, 5, ceil(1000 L))`` as in openBF), ``Pext`` [Pa] (the tube law's reference
  pressure), ``gamma_profile`` (default 2: friction ``2 (gamma + 2) pi mu / rho``), ``initial_flow``
  [m^3/s]; outlets: ``R1``, ``R2`` [Pa s/m^3], ``Cc`` [m^3/Pa] (three-element Windkessel; with ``R2``
  absent, openBF's rule ``R2 = R1 - rho c0 / A0`` is applied and reported) or ``Rt`` (reflection
  coefficient), ``Pout`` [Pa] (default 0).
* tube law: ``P = Pext + beta_o (sqrt(A/A0) - 1)``, ``beta_o = sqrt(pi/A0) h0 E / (1 - 0.5^2)``, i.e.
  cosim's artery law with ``beta = beta_o / sqrt(A0)``, ``P0 = Pext``.
* junctions: cosim solves every node with continuity of total pressure (paper,
  `eq:vessel_bif_char`); openBF uses static pressure at bifurcations and confluences.
* start: openBF starts at rest; cosim from the steady state under the mean inflow
  (:mod:`cosim.solve.initial_state`), unless a vessel sets ``initial_flow``. The periodic state is the
  same; it is reached in fewer cycles.

Keys that would change the result and that cosim does not implement (``inlet_impedance_matching:
true``, ``visco-elastic: true``) are errors; keys without effect on the result (``to_save``,
``outlet``, ``write_results``, ``output_directory``, ``jump``, ``initial_pressure``) are notes
on the terminal and in ``summary.json``. Where a file needs openBF's own reading to run, cosim
reads it so and warns (``cosim: warning:`` on the terminal, ``warnings`` in ``summary.json``):

* keys openBF does not know are ignored, as openBF ignores them (e.g. ``gamma profile`` with a
  space, in openBF's ``alastruey2007`` and ``matthys2007`` models: openBF reads only
  ``gamma_profile``, so both run with the default profile 2);
* an inlet table whose time goes back at some rows (openBF's ``circle_of_willis_inlet.dat``, rows
  15, 86, 91, 96: digitised samples): openBF interpolates it anyway (a binary search over the rows
  as listed, then linear interpolation between neighbouring rows); cosim sorts the rows by time
  and interpolates linearly. For that file the two readings differ by at most 1.9 % of the flow
  range at a few instants (0.11 % RMS over the cycle; the mean flow by 0.01 %). Two rows with the
  same time are an error.
"""

from __future__ import annotations

import difflib
import math
from collections import Counter
from pathlib import Path

import numpy as np

from cosim.model.boundary_conditions import RCR, Flow, PeriodicTable, Reflection
from cosim.core.errors import InputError
from cosim.io.limits import check_cells
from cosim.model.network import Network
from cosim.solve.observers import PeriodicState, Probe, standard_probes
from cosim.physics.blood import Blood
from cosim.solve.solver import CFL_LIMIT, NetworkSolver
from cosim.model.vessel import Vessel
from cosim.io.scenario_start import start, terminal_network
from cosim.io.yaml_file import read_yaml
from cosim.io.scenario_protocol import located_in

TOP_KEYS = {"project_name", "inlet_file", "write_results", "blood", "solver", "network",
            "output_directory"}
BLOOD_KEYS = {"rho", "mu"}
SOLVER_KEYS = {"Ccfl", "cycles", "jump", "convergence_tolerance"}
VESSEL_KEYS = {"label", "sn", "tn", "L", "E", "R0", "Rp", "Rd", "h0", "M", "Pext",
               "gamma_profile", "R1", "R2", "Cc", "Rt", "Pout", "outlet", "to_save",
               "inlet_impedance_matching", "initial_flow", "initial_pressure", "visco-elastic"}
NO_EFFECT = {"to_save", "outlet", "initial_pressure"}
SAMPLES_PER_CYCLE = 1000


def is_openbf(data) -> bool:
    """Whether a parsed YAML document is an openBF network file."""
    return isinstance(data, dict) and "network" in data and "project_name" in data


class OpenBFScenario:
    """An openBF network file, validated and translated into cosim's descriptions (the
    protocol :class:`cosim.io.scenario_protocol.Scenario`)."""

    format = "openbf"
    limits = True               # (openBF has no key that lifts them: --no-limits does)

    def __init__(self, data: dict, path: Path):
        self.path, self.base = path, path.parent
        self.components: dict = {}      # an openBF file places no 0-D component of its own
        self.source = str(path)
        self.load_notes: list[str] = []
        self.run_notes: list[str] = []
        self.warnings: list[str] = []     # where the file needs openBF's reading (unknown keys,
        #                                   an inlet table whose time goes back)
        self.terminals = "fmu"
        self.default_terminals = "fmu"     # openBF's Windkessel outlets run as the RCR FMU
        self._fmu_network = None
        self._grouped: dict[str, list[str]] = {}
        self._grouped_warnings: dict[str, list[str]] = {}
        self._unknown(data, TOP_KEYS, "")
        for key in ("project_name", "blood", "solver", "network"):
            if key not in data:
                raise self._err("missing value", key, allowed="an openBF network file")
        self.name = str(data["project_name"])
        blood = self._section(data, "blood", BLOOD_KEYS)
        solver = self._section(data, "solver", SOLVER_KEYS)
        rho = self._num(blood, "rho", "blood.rho", positive=True)
        mu = self._num(blood, "mu", "blood.mu", positive=True)
        self.blood = Blood(rho=rho, mu=mu, profile_order=2.0)
        self.ccfl = self._num(solver, "Ccfl", "solver.Ccfl", default=0.9, positive=True)
        if self.ccfl > 1:
            raise self._err("must not exceed 1", "solver.Ccfl", self.ccfl, "0 < Ccfl <= 1")
        cycles = int(self._num(solver, "cycles", "solver.cycles", default=100, positive=True))
        tol = self._num(solver, "convergence_tolerance", "solver.convergence_tolerance",
                        default=5.0, positive=True)
        if "jump" in solver:
            self.load_notes.append(f"solver.jump = {solver['jump']}: cosim samples "
                              f"{SAMPLES_PER_CYCLE} times per cycle")
        for key in ("write_results", "output_directory"):
            if key in data:
                self.load_notes.append(f"{key} is not used: cosim writes P, Q, A, u of every vessel "
                                  "into the folder given by --out")
        inlet = data.get("inlet_file", f"{self.name}_inlet.dat")
        self.inflow = self._inflow(self.base / str(inlet))
        self.period = self.inflow.period
        self.sample_interval = self.period / SAMPLES_PER_CYCLE
        net = data["network"]
        if not isinstance(net, list) or not net:
            raise self._err("the network must be a list of vessels", "network")
        self.vessels, self.friction, nodes, outlets, init_q = [], {}, [], {}, {}
        for i, spec in enumerate(net):
            v, node_pair, outlet, q0 = self._vessel(spec, f"network[{i}]")
            self.vessels.append(v)
            nodes.append(node_pair)
            if outlet is not None:
                outlets[node_pair[1]] = (outlet, v.name)
            if q0:
                init_q[v.name] = q0
        self.initial_flow = init_q
        starts = {a for a, _ in nodes}
        ends = {b for _, b in nodes}
        conditions = {}
        inlets = sorted(starts - ends)
        if not inlets:
            raise self._err("no inlet: every start node is fed by another vessel", "network")
        for n in inlets:
            conditions[n] = Flow(self.inflow)
        users = Counter(n for pair in nodes for n in pair)
        ending = {}
        for i, (_, b) in enumerate(nodes):
            ending.setdefault(b, i)
        for n in sorted(ends - starts):
            if users[n] > 1:
                continue
            if n not in outlets:
                vname = self.vessels[ending[n]].name
                raise self._err(f"vessel {vname!r} ends at node {n} where no other vessel starts, "
                                "and it has no outlet", f"network[{vname}]",
                                allowed="R1, R2, Cc (Windkessel) or Rt (reflection)")
            conditions[n] = outlets[n][0]
        for n, (_, vname) in outlets.items():
            if n not in conditions:
                self.load_notes.append(f"vessel {vname!r}: outlet keys ignored, node {n} is a junction")
        for grouped, into in ((self._grouped, self.load_notes),
                              (self._grouped_warnings, self.warnings)):
            for msg, labels in grouped.items():
                shown = ", ".join(labels[:3]) + (f" and {len(labels) - 3} more"
                                                 if len(labels) > 3 else "")
                into.append(f"{msg}, in {shown}")
        self.network = Network.from_nodes(self.vessels, nodes, conditions, source=self.source)
        mids = tuple(f"{v.name}@x2" for v in self.vessels)
        self._stop_args = dict(tolerance=tol, max_cycles=max(cycles, 2), metric="rms_mmHg",
                               probes=mids)
        self.plots = True
        # openBF starts at rest; cosim starts from the mean-flow steady state (same periodic state,
        # fewer cycles to reach it). Set to "rest" to start as openBF does.
        self.initial_state = "rest" if init_q else "mean_flow"

    # -- building blocks ----------------------------------------------------------------------
    def _err(self, what, key, value=None, allowed=None):
        return InputError(what, source=self.source, key=key, value=value, allowed=allowed)

    def _unknown(self, d: dict, known: set, where: str, label: str | None = None):
        """Keys openBF does not know: ignored, as openBF ignores them, with a warning (one per
        key and message, naming the vessels)."""
        for k in d:
            if k not in known:
                hint = difflib.get_close_matches(str(k).replace(" ", "_"), sorted(known), n=1)
                msg = (f"{'vessel key ' if label else where}{k!r}: not an openBF key, ignored "
                       "as openBF ignores it" + (f" (did you mean {hint[0]!r}? openBF and "
                                                 "cosim use its default)" if hint else ""))
                if label:
                    self._grouped_warnings.setdefault(msg, []).append(label)
                else:
                    self.warnings.append(msg)

    def _section(self, data, key, known):
        sec = data[key]
        if not isinstance(sec, dict):
            raise self._err("must be a mapping", key)
        self._unknown(sec, known, f"{key}.")
        return sec

    def _num(self, d, key, where, *, default=None, positive=False, required=True):
        if key not in d:
            if default is not None or not required:
                return default
            raise self._err("missing value", where)
        v = d[key]
        if isinstance(v, str):  # YAML 1.1 reads 700.0e3 (no exponent sign) as a string
            try:
                v = float(v)
            except ValueError:
                pass
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self._err("must be a number (SI units)", where, v)
        if positive and not v > 0:
            raise self._err("must be positive", where, v, "> 0")
        return float(v)

    def _inflow(self, path: Path) -> PeriodicTable:
        t, q = _read_inlet(path)
        back = [k + 2 for k in np.flatnonzero(np.diff(t) <= 0)]     # 1-based, the later row
        if back:
            order = np.argsort(t, kind="stable")
            t, q = t[order], q[order]
            same = np.flatnonzero(np.diff(t) == 0)
            if same.size:
                raise InputError(f"time {t[same[0]]:.9g} s is given twice", source=str(path),
                                 allowed="one flow per time")
            rows = ", ".join(map(str, back[:6])) + (" ..." if len(back) > 6 else "")
            self.warnings.append(
                f"inlet file {path.name}: times go back at row(s) {rows} (openBF reads such a "
                "table by interpolation and runs); cosim sorts the rows by time and "
                "interpolates linearly between them, as samples of one period of "
                f"{t[-1]:.6g} s (openBF interpolates between the rows in the file's order, so "
                "the two readings differ near these rows)")
        table = PeriodicTable(t, q, source=str(path), closed=True, check_closure=False)
        if table.t0 != 0.0:
            raise InputError("an openBF inlet file starts at t = 0", source=str(path),
                             value=table.t0, allowed="first time 0")
        jump = abs(table.v[-1] - table.v[0])
        if jump > 1e-3 * (np.ptp(table.v) or 1.0):
            self.load_notes.append(f"inlet file {path.name}: last flow differs from the first by "
                              f"{jump:.3g} m^3/s (a jump every cycle, as in openBF)")
        return table

    def _vessel(self, spec, where):
        if not isinstance(spec, dict):
            raise self._err("each vessel must be a mapping", where)
        label = spec.get("label")
        if not isinstance(label, str) or not label:
            raise self._err("missing value", f"{where}.label")
        where = f"network[{label}]"
        self._unknown(spec, VESSEL_KEYS, f"{where}.", label)
        for key in ("sn", "tn"):
            if key not in spec:
                raise self._err("missing value", f"{where}.{key}")
        for key in ("inlet_impedance_matching", "visco-elastic"):
            if spec.get(key):
                raise self._err("not supported by cosim", f"{where}.{key}", spec[key],
                                "false (or leave it out)")
        for key in NO_EFFECT & set(spec):
            self._grouped.setdefault(f"vessel key {key!r}: no effect in cosim", []).append(label)
        L = self._num(spec, "L", f"{where}.L", positive=True)
        E = self._num(spec, "E", f"{where}.E", positive=True)
        if "R0" in spec:
            rp = rd = self._num(spec, "R0", f"{where}.R0", positive=True)
        elif "Rp" in spec:
            rp = self._num(spec, "Rp", f"{where}.Rp", positive=True)
            rd = self._num(spec, "Rd", f"{where}.Rd", default=rp, positive=True)
        else:
            raise self._err("missing value: give R0, or Rp (and Rd)", f"{where}.R0")
        m_file = self._num(spec, "M", f"{where}.M", default=5, positive=True)
        M = max(int(m_file), 5, math.ceil(L * 1e3))
        pext = self._num(spec, "Pext", f"{where}.Pext", default=0.0)
        gamma = self._num(spec, "gamma_profile", f"{where}.gamma_profile", default=2.0,
                          positive=True)
        radius = lambda x: rp + (rd - rp) * x / L  # noqa: E731
        if "h0" in spec:
            h0 = self._num(spec, "h0", f"{where}.h0", positive=True)
        else:
            h0 = lambda x: radius(x) * (0.2802 * np.exp(-505.3 * radius(x))  # noqa: E731
                                        + 0.1324 * np.exp(-11.14 * radius(x)))
        area = lambda x: np.pi * radius(x) ** 2  # noqa: E731
        check_cells([(where, L, L / M)], limits=True, source=self.source, blame="L")
        try:
            v = Vessel.artery(label, L, L / M, area, E=E, h0=h0, P0=pext)
        except InputError as err:
            raise self._err(str(err), where) from None
        self.friction[label] = 2 * (gamma + 2) * math.pi * self.blood.mu / self.blood.rho
        outlet = self._outlet(spec, where, v)
        q0 = self._num(spec, "initial_flow", f"{where}.initial_flow", default=0.0)
        return v, (str(spec["sn"]), str(spec["tn"])), outlet, q0

    def _outlet(self, spec, where, v: Vessel):
        pout = self._num(spec, "Pout", f"{where}.Pout", default=0.0)
        if spec.get("R1") or spec.get("R2") or spec.get("Cc"):
            r1 = self._num(spec, "R1", f"{where}.R1", positive=True)
            cc = self._num(spec, "Cc", f"{where}.Cc", positive=True)
            r2 = self._num(spec, "R2", f"{where}.R2", default=0.0)
            if not r2:
                a0, beta = v.law.A0[-1], v.law.k[-1]
                z0 = self.blood.rho * math.sqrt(beta * math.sqrt(a0) / (2 * self.blood.rho)) / a0
                r2 = r1 - z0
                self.load_notes.append(f"{where}: no R2; openBF's rule R2 = R1 - rho c0/A0 = "
                                  f"{r2:.4g} Pa s/m^3 applied")
                if r2 <= 0:
                    raise self._err("R1 is below the vessel's characteristic impedance, so "
                                    "openBF's R2 = R1 - rho c0/A0 is not positive", f"{where}.R1",
                                    r1, f"> {z0:.4g} Pa s/m^3")
            return RCR(r1, r2, cc, pout)
        if "Rt" in spec:
            return Reflection(self._num(spec, "Rt", f"{where}.Rt"))
        return None

    # -- what the run needs ----------------------------------------------------------------------
    @property
    def notes(self) -> list[str]:
        """Notes on the file, and on the last solver built."""
        return self.load_notes + self.run_notes

    @property
    def stop(self) -> PeriodicState:
        """A new stopping rule (openBF's: RMS change of the mid-length pressures)."""
        return PeriodicState(self.period, **self._stop_args)

    def solver(self, terminals: str | None = None, threads: int | str | None = None
               ) -> NetworkSolver:
        """A new solver; RCR and resistance outlets run as cosim's FMUs unless ``terminals``
        is ``"native"``; ``threads`` as :class:`~cosim.solve.solver.NetworkSolver` (default: auto;
        see :meth:`cosim.io.scenario.Scenario.solver`)."""
        self.terminals = terminals or self.default_terminals
        self.run_notes = []
        cfl = min(self.ccfl, 0.9) * CFL_LIMIT[2]
        solver = NetworkSolver(terminal_network(self), self.blood, order=2, limiter="mc",
                               cfl=cfl, friction=self.friction,
                               initial_flow=self.initial_flow or 0.0, threads=threads)
        start(solver, self.initial_state, self.period, self.run_notes)
        return solver

    def probes(self) -> list[Probe]:
        return standard_probes(self.vessels)

    def size_keys(self) -> tuple[str, list[str]]:
        """The keys that set a run's length in time and each vessel's cells (for the limits)."""
        return "solver.cycles", [f"network[{v.name}].L" for v in self.vessels]

    def located(self):
        """A block whose input errors without a file name this one."""
        return located_in(self.path)


def _read_inlet(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The two columns ``t [s], Q [m^3/s]`` of an openBF inlet file (whitespace- or
    comma-separated, ``#`` comments), in the file's order."""
    if not path.is_file():
        raise InputError("inlet file not found", source=str(path),
                         allowed="the file named by inlet_file, or <project_name>_inlet.dat "
                                 "beside the network file")
    try:
        text = path.read_text()
    except (OSError, ValueError) as err:
        raise InputError(f"cannot read the inlet file: {err}", source=str(path)) from None
    rows = []
    for k, line in enumerate(text.splitlines(), start=1):
        cells = line.replace(",", " ").split()
        if not cells or cells[0].startswith("#"):
            continue
        if len(cells) != 2:
            raise InputError(f"line {k} has {len(cells)} column(s)", source=str(path),
                             allowed="two columns: t [s], Q [m^3/s]")
        try:
            rows.append((float(cells[0]), float(cells[1])))
        except ValueError:
            raise InputError(f"line {k} is not two numbers", source=str(path),
                             value=line.strip(), allowed="two columns: t [s], Q [m^3/s]") from None
    if len(rows) < 2:
        raise InputError("an inlet file needs at least two rows", source=str(path))
    data = np.array(rows)
    return data[:, 0], data[:, 1]


def load(path: Path, data: dict | None = None) -> OpenBFScenario:
    path = Path(path)
    if data is None:
        data = read_yaml(path)
    return OpenBFScenario(data, path)
