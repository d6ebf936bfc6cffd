"""A vessel network's state, time step and stepping (the Python side of the hot loop).

The state is small and mutable (``A``, ``Q`` per cell, packed over all vessels, and the end
conditions' own states); the description (:class:`~cosim.model.network.Network`,
:class:`~cosim.physics.Blood`) is immutable. Time is ``t = t_start + n dt`` with an integer step
counter ``n``, never an accumulated sum; ``t_start`` moves only when ``dt`` changes.

Time step. With ``dt=None`` the step is chosen from the CFL condition
``dt max(|u| + sqrt(3) gamma) / dx <= cfl`` over all vessels (``cfl`` defaults to 0.9 of the
scheme's limit) and, in a run, made to divide the sampling interval so that samples fall on
steps; if the wave speed grows during the run, the chunk that would break the limit is redone
with a smaller step. A fixed ``dt`` is checked at every step; a violation raises
:class:`~cosim.core.errors.NumericalError` naming the vessel, the time and the admissible ``dt``.
The limit is 1 for both schemes (paper, `ch:FEM_1D_vessel`). The second-order scheme is proven to
keep areas positive only up to 1/2 (Audusse et al. 2004); with an automatic step, a chunk that
loses positivity is redone once at Courant 0.45, which then stays the target. These rules are
:class:`cosim.solve.step_policy.StepPolicy`; the packed layout is :mod:`cosim.solve.packing`; this class
holds the state and steps it (0-D components included: its :class:`~cosim.solve.coupling.Coupling`, ``solver.coupling``).

The packed arrays are the fields of its bundles (:mod:`cosim.numerics.bundles`), read by name:
``solver.off`` is ``solver.layout.off``, ``solver.endA`` is ``solver.work.endA`` (a
:class:`BundleField` each), so that a field added to a bundle shifts no name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import set_num_threads

from cosim.model.boundary_conditions import EndCondition, Periodic
from cosim.core.errors import CosimError, InputError, NumericalError
from cosim.model.network import END, START, Network
from cosim.solve.packing import pack, work_arrays
from cosim.solve.threads import ThreadGovernor, threads_for
from cosim.numerics import codes
from cosim.numerics.bundles import Ends, ProbePlan, Scheme
from cosim.numerics.kinetic import max_wave_speed
from cosim.numerics.ports import MODE_IMPLICIT, MODE_LAGGED
from cosim.numerics.stepper import advance, periodic_ends, sample_probes, vessel_ends
from cosim.physics.blood import Blood
from cosim.physics.tube_laws import VEIN, VEIN_EPS, invariant_integral
from cosim.solve.coupling import Coupling
from cosim.solve.step_policy import CFL_LIMIT, StepPolicy
from cosim.model.vessel import Vessel

LIMITERS = {"minmod": codes.LIMITER_MINMOD, "mc": codes.LIMITER_MC}
INTERFACES = {"implicit": MODE_IMPLICIT, "lagged": MODE_LAGGED}
_SIDE_NAMES = ("start (x = 0)", "end (x = L)")


class BundleField:
    """A field of one of the solver's bundles, read as an attribute of the solver:
    ``off = BundleField("layout")`` makes ``solver.off`` the array ``solver.layout.off``."""

    def __init__(self, bundle: str, field: str | None = None):
        self.bundle, self.field = bundle, field

    def __set_name__(self, owner, name):
        self.field = self.field or name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return getattr(getattr(obj, self.bundle), self.field)

    def __set__(self, obj, value):
        raise AttributeError(f"solver.{self.field} is solver.{self.bundle}.{self.field}: change "
                             "its values in place")


class CouplingField:
    """An attribute of the solver's :class:`~cosim.solve.coupling.Coupling`, read and set
    through the solver (``solver.ports`` is ``solver.coupling.ports``)."""

    def __init__(self, field: str):
        self.field = field

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return getattr(obj.coupling, self.field)

    def __set__(self, obj, value):
        setattr(obj.coupling, self.field, value)


@dataclass
class Snapshot:
    A: np.ndarray
    Q: np.ndarray
    end_state: np.ndarray
    diag: np.ndarray
    vol: np.ndarray
    n: int
    steps_total: int
    components: object = None   # the components' FMU states (cosim.solve.coupling.ComponentSnapshot)


class NetworkSolver:
    """Steps a vessel network with the kinetic scheme of order 1 (the paper's) or 2.

    Parameters: the network and the blood; ``order`` 1 or 2; ``limiter`` ``"mc"`` (the
    default, as in scenario files) or ``"minmod"`` (order 2); ``dt`` [s] or None for a
    CFL-chosen step; ``cfl`` the target Courant number of a chosen step; the initial state
    (at t = 0) as pressures [Pa] and flows [m^3/s]: a number for all cells, an array over the
    packed cells, or a dict of per-vessel values
    (default: each cell's ``P0``, i.e. ``A = A0``, and no flow). ``friction`` overrides the
    blood's friction coefficient per vessel (openBF's per-vessel ``gamma_profile``).
    ``interface`` is how vessel ends exchange with 0-D components (FMUs, :class:`~cosim.
    components.Port` ends): ``"implicit"`` (default; no lag, :mod:`cosim.numerics.ports`) or
    ``"lagged"`` (explicit exchange, for comparison). The components start at the first step.
    """

    # the packed layout (cosim.numerics.bundles.Layout): each name reads its own field
    off = BundleField("layout")
    law = BundleField("layout")
    A0 = BundleField("layout")
    K = BundleField("layout")
    P0 = BundleField("layout")
    fA0 = BundleField("layout")
    fK = BundleField("layout")
    fP0 = BundleField("layout")
    fgen = BundleField("layout")
    rA0 = BundleField("layout")
    iK = BundleField("layout")
    frA0 = BundleField("layout")
    cK = BundleField("layout")
    icK = BundleField("layout")
    fast = BundleField("layout")
    periodic = BundleField("layout")
    kf = BundleField("layout")
    gsin = BundleField("layout")
    dx = BundleField("layout")
    jptr = BundleField("layout")
    jend = BundleField("layout")
    # the outputs of a step (cosim.numerics.bundles.Work): end states, volumes, diagnostics
    endA = BundleField("work")
    endU = BundleField("work")
    vol = BundleField("work")
    diag = BundleField("work")
    # the 0-D components (cosim.solve.coupling.Coupling)
    components = CouplingField("components")
    ports = CouplingField("ports")
    component_vars = CouplingField("variables")         # recorded (component, variable)
    component_variables = CouplingField("variable_names")   # their names '<component>.<var>'
    components_started = CouplingField("started")

    def __init__(self, network: Network, blood: Blood, *, order: int = 2,
                 limiter: str = "mc", dt: float | None = None, cfl: float | None = None,
                 initial_pressure=None, initial_flow=0.0,
                 friction: dict | None = None, interface: str = "implicit",
                 threads: int | None = None):
        if order not in CFL_LIMIT:
            raise InputError("unknown scheme order", key="order", value=order, allowed="1 or 2")
        if limiter not in LIMITERS:
            raise InputError("unknown limiter", key="limiter", value=limiter,
                             allowed=", ".join(LIMITERS))
        if interface not in INTERFACES:
            raise InputError("unknown interface", key="interface", value=interface,
                             allowed=", ".join(INTERFACES))
        self.interface = interface
        self.network, self.blood = network, blood
        self.order, self.limiter = order, limiter
        self.policy = StepPolicy(order, cfl, dt)
        self.cfl_limit = self.policy.cfl_limit
        vessels = network.vessels
        nv = len(vessels)
        self.names = [v.name for v in vessels]
        packed = pack(network, blood, friction)
        self.layout = lay = packed.layout
        self.conditions = packed.conditions
        self.end_kind, self.end_par, self.end_st = packed.end_kind, packed.end_par, packed.end_st
        self.ends = Ends(self.end_kind, self.end_par, self.end_st)
        # state
        nc = int(self.off[-1])
        P = self.P0.copy() if initial_pressure is None else self._per_cell(initial_pressure, "initial_pressure")
        self.A = np.empty(nc)
        for i, v in enumerate(vessels):
            sl = self.cells(i)
            self.A[sl] = v.law.area(P[sl])
            if np.any(~(self.A[sl] > 0)):
                raise InputError("the initial pressure gives a non-positive area",
                                 source=f"vessel {v.name!r}", key="initial_pressure")
        self.Q = self._per_cell(initial_flow, "initial_flow")
        self.reset_incoming_invariants()
        self.threads = threads_for(nc, threads)
        work = work_arrays(network, lay, self.threads)
        self.governor = ThreadGovernor(self.threads, len(work.blocks) - 1)
        self.work = work._replace(parallel=self.governor.state)   # the compiled governor's
        self._diag_scratch = np.zeros(codes.DIAG_SIZE)
        self._work_sampling = self.work._replace(diag=self._diag_scratch)
        self._no_plan = (ProbePlan(*(np.zeros(0, dtype=np.int64),) * 3, np.zeros(0)), 0,
                         np.zeros((1, 4, 0)))
        self.end_series = np.zeros((2 * nv, 1))   # end-condition waveforms at the steps
        self._timed = [e for e, c in self.conditions.items() if c.kind in codes.TIME_DEPENDENT]
        self.scheme = Scheme(order, LIMITERS[limiter], float(self.cfl_limit))
        self.coupling = Coupling(self)
        self.steps_total = 0
        self.dt_changes = 0
        self.t_start = 0.0
        self.n = 0
        self.fixed_dt = self.policy.fixed
        if self.fixed_dt:
            self.dt = float(dt)
            self._check_fixed_dt()
        else:
            self.dt = self.stable_dt()

    def reset_incoming_invariants(self):
        """Take the current state as the reference of non-reflecting and reflection ends."""
        rho = self.blood.rho
        for e in range(2 * len(self.network.vessels)):
            i, side = divmod(e, 2)
            c = self.off[i] if side == 0 else self.off[i + 1] - 1
            s = -1.0 if side == 0 else 1.0
            u = self.Q[c] / self.A[c]
            I = invariant_integral(self.law[i], self.A[c], self.A0[c], self.K[c], rho)
            self.end_st[e, codes.ST_WIN] = u - s * I
            self.end_st[e, codes.ST_WOUT] = u + s * I

    def _per_cell(self, value, key) -> np.ndarray:
        nc = int(self.off[-1])
        if isinstance(value, dict):
            out = self.P0.copy() if key == "initial_pressure" else np.zeros(nc)
            for name, val in value.items():
                out[self.cells(self.network.index(name))] = val
            return out
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0 or arr.size == nc:
            return np.array(np.broadcast_to(arr, (nc,)), dtype=float)
        raise InputError(f"{key} has {arr.size} values for {nc} cells", key=key)

    def cells(self, vessel: int | str) -> slice:
        """The slice of a vessel's cells in the packed arrays."""
        i = self.network.index(vessel) if isinstance(vessel, str) else vessel
        return slice(int(self.off[i]), int(self.off[i + 1]))

    # -- time ------------------------------------------------------------------------------
    @property
    def cfl(self) -> float:
        """The target Courant number of an automatic step (:mod:`cosim.solve.step_policy`)."""
        return self.policy.cfl

    @property
    def t(self) -> float:
        """Current time [s] = t_start + n dt."""
        return self.t_start + self.n * self.dt

    def wave_rates(self) -> np.ndarray:
        """max(|u| + sqrt(3) gamma) / dx per vessel [1/s]."""
        rho = self.blood.rho
        out = np.empty(len(self.names))
        for i in range(len(self.names)):
            sl = self.cells(i)
            out[i] = max_wave_speed(self.A[sl], self.Q[sl], self.law[i], self.A0[sl],
                                    self.K[sl], rho) / self.dx[i]
        return out

    def stable_dt(self) -> float:
        """The largest step with Courant number ``cfl`` in the current state [s]."""
        return self.cfl / self.wave_rates().max()

    def set_dt(self, dt: float, *, counted: bool = True):
        """Change the step; time continues from the current ``t``."""
        self.t_start = self.t
        self.n = 0
        self.dt = float(dt)
        self.dt_changes += counted

    def _check_fixed_dt(self):
        rates = self.wave_rates()
        i = int(rates.argmax())
        adm = self.cfl_limit / rates[i]
        if self.dt > adm:
            raise NumericalError(
                f"dt = {self.dt:.6g} s violates the CFL condition", vessel=self.names[i],
                time=self.t, hint=f"the admissible dt is <= {adm:.6g} s (Courant limit "
                f"{self.cfl_limit} of the order-{self.order} scheme, dx = {self.dx[i]:.6g} m)")

    # -- stepping --------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """The state (vessels, ends, counters and the components' FMU states), to redo a
        chunk with :meth:`restore`."""
        comps = None
        if self.components:
            self.start_components()
            comps = self.coupling.snapshot()
        return Snapshot(self.A.copy(), self.Q.copy(), self.end_st.copy(), self.diag.copy(),
                        self.vol.copy(), self.n, self.steps_total, comps)

    def restore(self, s: Snapshot):
        self.A[:], self.Q[:], self.end_st[:], self.diag[:], self.vol[:] = (
            s.A, s.Q, s.end_state, s.diag, s.vol)
        self.n, self.steps_total = s.n, s.steps_total
        if s.components is not None:
            self.coupling.restore(s.components)

    def start_components(self, should_stop=None) -> bool:
        """Start (instantiate or reset, initialize) the FMU components at the current state;
        done once, before the first step. ``should_stop``: asked before each component, a
        non-empty answer stops the start-up (returns False)."""
        if self.coupling.released:
            raise CosimError("this solver's FMU components were freed when its run ended "
                             "(cosim.solve.run_loop.release_components): build a new solver "
                             "(scenario.solver()) to run again")
        if not self.coupling.started:
            if not self.coupling.start(should_stop):
                return False
            self.volume_at_start = self.blood_volume()
        return True

    #: the output by which a component reports the blood volume it holds [m^3]
    VOLUME_OUTPUT = "V_total"

    def is_closed_loop(self) -> bool:
        """Every free end of the network is joined to a component that reports its volume
        (:data:`VOLUME_OUTPUT`): the blood volume of vessels and components is then conserved."""
        return bool(self.conditions) and all(
            getattr(c, "component", None) is not None
            and self.VOLUME_OUTPUT in c.component.fmu.variables
            for c in self.conditions.values())

    def blood_volume(self) -> dict | None:
        """The blood volume [m^3] in the vessels and in each component that reports one (its
        ``V_total`` output), and their sum; None without such a component."""
        reporting = [c for c in self.components if self.VOLUME_OUTPUT in c.fmu.variables]
        if not reporting:
            return None
        parts = {c.name: c.fmu.get(self.VOLUME_OUTPUT) for c in reporting}
        vessels = self.volume()
        return {"vessels_m3": vessels, "components_m3": parts,
                "total_m3": vessels + sum(parts.values()), "t": self.t}

    def fill_series(self, m: int):
        """The time-dependent end conditions' values at the m + 1 step times of the next m
        steps (``end_series``), and the components' waveform inputs at their midpoints."""
        if self.end_series.shape[1] < m + 1:
            self.end_series = np.zeros((self.end_series.shape[0], m + 1))
        if self._timed:
            times = self.t_start + (self.n + np.arange(m + 1)) * self.dt
            for e in self._timed:
                self.end_series[e, :m + 1] = self.conditions[e].waveform(times)
        if self.components:
            self.coupling.fill_inputs(m)

    def advance(self, m: int, plan=None, sample_every: int = 0, samples=None,
                comp_samples=None, sample_offset: int = 0):
        """Advance by m steps, recording the probes of ``plan`` into ``samples`` (and the
        components' variables into ``comp_samples``) every ``sample_every`` steps, counted from
        ``sample_offset`` steps before this call. Raises NumericalError on failure (state:
        last good step). On several threads the steps may run in sub-pieces on one thread or
        on the blocks' threads, as the :class:`~cosim.solve.threads.ThreadGovernor` measures
        to be faster (same numbers either way)."""
        if m <= 0:
            return
        self.start_components()
        if plan is None:
            plan, sample_every, samples = self._no_plan
        if comp_samples is None:
            comp_samples = np.zeros((max(len(samples), 1), len(self.ports.probe_comp)))
        if self.threads > 1:
            set_num_threads(self.threads)
        pieces = self.governor.plan(m)
        done = 0
        for parallel, steps in pieces:
            self.fill_series(steps)
            self.governor.apply(parallel)
            status, k, v, where, value = advance(
                self.A, self.Q, self.layout, self.ends, self.end_series, self.scheme, self.work,
                self.ports, self.dt, steps, self.t_start, self.n, sample_every,
                sample_offset + done, plan, samples, comp_samples)
            self.n += k
            self.steps_total += k
            if status != codes.OK:
                self.raise_failure(status, v, where, value)
            done += steps

    def raise_failure(self, status, v, where, value, *, in_step: bool = True):
        """Raise the NumericalError of a failed status of the compiled loop (vessel ``v``,
        cell or end ``where``, the failing ``value``), naming vessel, position and time."""
        t_fail = self.t + self.dt if in_step else self.t
        if status == codes.FAIL_CFL:
            rates = self.wave_rates()
            i = int(rates.argmax())
            adm = self.cfl_limit / value
            raise _CflViolation(
                f"dt = {self.dt:.6g} s violates the CFL condition (max (|u| + sqrt3 gamma)/dx = "
                f"{value:.4g} 1/s)", vessel=self.names[i], time=self.t,
                hint=f"the admissible dt is <= {adm:.6g} s", admissible=adm)
        name = self.names[v]
        vessel = self.network.vessels[v]
        if status in (codes.FAIL_AREA, codes.FAIL_EDGE):
            i = max(where, 0)
            c = int(self.off[v]) + i
            A, A0 = (value if np.isfinite(value) else self.A[c]), self.A0[c]
            if status == codes.FAIL_EDGE:
                what = "non-positive reconstructed area"
            elif not np.isfinite(A) or not np.isfinite(self.Q[c]):
                what = "non-finite area or flow (NaN)"
            elif A <= 0:
                what = "negative area"
            elif self.law[v] == VEIN and A < 2.0 * A0:  # the last good state may be in range
                what = f"vein collapsed below {VEIN_EPS:g} A0 (outside the range of its tube law)"
            elif self.law[v] == VEIN:
                what = "vein distended beyond the range of its tube law (A > 4 A0)"
            else:
                what = "non-positive or non-finite area"
            err = NumericalError(what, vessel=name, time=t_fail, position=float(vessel.x[i]),
                                 hint=f"A = {A:.4g} m^2, A0 = {A0:.4g} m^2 near the failure")
            err.positivity = True
            raise err
        if status == codes.FAIL_NEWTON:
            cond = self.conditions[2 * v + where]
            raise NumericalError(
                f"Newton's method did not converge at the {self._end_name(v, where)} "
                f"({cond.describe()})", vessel=name, time=t_fail,
                position=0.0 if where == 0 else vessel.length,
                hint="the condition may have no subcritical end state (a prescribed flow "
                     "beyond what the vessel can carry at |u| < c, or a pressure outside the "
                     "tube law's range)")
        if status in (codes.FAIL_FMU, codes.FAIL_COUPLING):
            raise self.coupling.error(status, v, where, t_fail)
        if status == codes.FAIL_JUNCTION:
            j = self.network.junctions[where]
            members = ", ".join(self.names[i] for i, _ in j.ends)
            raise NumericalError(f"Newton's method did not converge at junction {j.name!r} "
                                 f"(vessels {members})", vessel=name, time=t_fail)
        raise NumericalError(f"stepper failed with status {status}", vessel=name, time=t_fail)

    def _end_name(self, v, side):
        if len(self.names) == 1:
            return ("inlet (x = 0)", "outlet (x = L)")[side]
        return _SIDE_NAMES[side]

    def advance_chunk(self, m: int, plan=None, sample_interval: float | None = None,
                      samples=None, comp_samples=None, *, piece=None, between=None) -> bool:
        """Advance m steps; with an automatic dt, redo the chunk with a smaller step when the
        CFL limit would be broken. With a probe plan, record ``len(samples)`` samples evenly
        over the chunk (``sample_interval`` apart, a whole number of steps).

        The chunk may be advanced in pieces of at most ``piece()`` steps, with ``between()``
        asked after each: True stops the chunk there (returns False; the state and the samples
        are those of the last piece). A redo always starts again from the chunk's start, so
        the result does not depend on the pieces (nor on the wall time that sizes them).
        Returns True when the chunk is complete."""
        while True:
            snap = self.snapshot()
            self.chunk_start_n = self.n
            try:
                every = 0 if plan is None else int(round(sample_interval / self.dt))
                done = 0
                while done < m:
                    size = m - done if piece is None else min(m - done, max(1, int(piece())))
                    self.advance(size, plan, every, samples, comp_samples, sample_offset=done)
                    done += size
                    if done < m and between is not None and between():
                        return False
                return True
            except NumericalError as err:
                span = m * self.dt
                unit = span if plan is None else sample_interval
                rate = self.wave_rates().max() if getattr(err, "positivity", False) else 0.0
                dt = self.policy.redo_step(err, self.dt, unit, rate)   # or raises
                self.restore(snap)
                self.set_dt(dt)
                m = int(round(span / self.dt))

    # -- observation -----------------------------------------------------------------------
    def refresh_end_states(self):
        """Compute the end states (A*, u*) of every vessel end in the current state."""
        self.start_components()
        values = np.zeros(2 * len(self.names))
        for e in self._timed:
            values[e] = float(self.conditions[e].waveform(np.array([self.t]))[0])
        st, v, where, _ = vessel_ends(self.A, self.Q, self.layout, self.ends, values, 0.0,
                                      self.t, self.scheme, self._work_sampling, self.ports)
        if st != codes.OK:
            self.raise_failure(st, v, where, math.nan, in_step=False)
        periodic_ends(self.A, self.Q, self.off, self.periodic, self.endA, self.endU)

    def probe_plan(self, vessel_index: np.ndarray, x: np.ndarray):
        """Interpolation plan for probes at (vessel, x [m]): linear between the ends and the
        cell centres. Use with :meth:`sample`."""
        vessel_index = np.asarray(vessel_index, dtype=np.int64)
        x = np.asarray(x, dtype=float)
        lo, hi, w = (np.zeros(len(x), dtype=np.int64), np.zeros(len(x), dtype=np.int64),
                     np.zeros(len(x)))
        for k, (i, xk) in enumerate(zip(vessel_index, x)):
            v = self.network.vessels[i]
            nodes = np.concatenate(([0.0], v.x, [v.length]))
            j = int(np.clip(np.searchsorted(nodes, xk, side="right") - 1, 0, len(nodes) - 2))
            lo[k], hi[k] = j, j + 1
            w[k] = (xk - nodes[j]) / (nodes[j + 1] - nodes[j])
        return ProbePlan(vessel_index, lo, hi, w)

    def sample(self, plan) -> np.ndarray:
        """(4, probes) array of A, Q, u, P [SI] at the probes of a :meth:`probe_plan`."""
        self.refresh_end_states()
        out = np.empty((4, len(plan.vessel)))
        sample_probes(self.A, self.Q, self.layout, self.endA, self.endU, plan, out)
        return out

    def volume(self) -> float:
        """Blood volume in all vessels [m^3]."""
        return float(sum(self.A[self.cells(i)].sum() * self.dx[i] for i in range(len(self.names))))

    def boundary_volume_in(self) -> float:
        """Net volume that entered the network through its free ends [m^3]."""
        total = 0.0
        for e in self.conditions:
            if self.end_kind[e] != codes.END_PERIODIC:
                total += self.vol[e] if e % 2 == 0 else -self.vol[e]
        return float(total)

    def capacitor_pressure(self, vessel: int | str, side: int) -> float | None:
        i = self.network.index(vessel) if isinstance(vessel, str) else vessel
        e = 2 * i + side
        return float(self.end_st[e, codes.ST_PC]) if self.end_kind[e] == codes.END_RCR else None

    def counters(self) -> dict:
        extra = {}
        if self.components:
            extra = {"components": self.coupling.counters()}
        return extra | {
            "steps": int(self.steps_total),
            "dt": self.dt,
            "dt_changes": int(self.dt_changes),
            "max_courant": float(self.diag[codes.DIAG_COURANT]),
            "newton_iterations_ends": int(self.diag[codes.DIAG_NEWTON]),
            "newton_max_iterations_end": int(self.diag[codes.DIAG_NEWTON_MAX]),
            "newton_iterations_junctions": int(self.diag[codes.DIAG_JUNCTION]),
            "net_volume_in_m3": self.boundary_volume_in(),
        } | self.governor.counters() | self._volume_counters()

    def _volume_counters(self) -> dict:
        """The blood volume now and at the start, and for a closed loop its relative change
        over the run (``over_s`` seconds)."""
        start = getattr(self, "volume_at_start", None)
        now = self.blood_volume() if self.components_started else None
        if start is None or now is None:
            return {}
        out = {"blood_volume": {"start": start, "end": now, "closed_loop": self.is_closed_loop()}}
        if out["blood_volume"]["closed_loop"]:
            drift = (now["total_m3"] - start["total_m3"]) / start["total_m3"]
            out["blood_volume"]["relative_change"] = drift
            out["blood_volume"]["over_s"] = now["t"] - start["t"]
        return out


class VesselSolver(NetworkSolver):
    """One vessel with a condition at each end (``left`` at x = 0, ``right`` at x = L)."""

    def __init__(self, vessel: Vessel, blood: Blood, left: EndCondition, right: EndCondition,
                 **kwargs):
        if isinstance(left, Periodic) != isinstance(right, Periodic):
            raise InputError("a periodic vessel needs Periodic() at both ends", key="boundary")
        super().__init__(Network.single(vessel, left, right), blood, **kwargs)
        self.vessel, self.left, self.right = vessel, left, right

    def end_states(self):
        """(A, u) at x = 0 and x = L in the current state."""
        self.refresh_end_states()
        return [(self.endA[0], self.endU[0]), (self.endA[1], self.endU[1])]

    def sample_at(self, x):
        """A, Q, u, P at positions x [m] of the vessel."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        return tuple(self.sample(self.probe_plan(np.zeros(len(x), dtype=int), x)))

    @property
    def capacitor_pressures(self):
        return [self.capacitor_pressure(0, START), self.capacitor_pressure(0, END)]

    def counters(self) -> dict:
        c = super().counters()
        c["volume_in_at_x0_m3"] = float(self.vol[0])
        c["volume_out_at_L_m3"] = float(self.vol[1])
        return c


class _CflViolation(NumericalError):
    def __init__(self, what, *, vessel, time, hint, admissible):
        super().__init__(what, vessel=vessel, time=time, hint=hint)
        self.what, self.hint, self.admissible = what, hint, admissible
