"""One vessel with its two end conditions: state, time step and stepping (the Python side).

The state is small and mutable (``A``, ``Q`` per cell, the end conditions' own states);
the description (:class:`~cosim.vessel.Vessel`, :class:`~cosim.physics.Blood`, the conditions)
is immutable. Time is ``t = t_start + n dt`` with an integer step counter ``n``, never an
accumulated sum; ``t_start`` moves only when ``dt`` changes.

Time step. With ``dt=None`` the step is chosen from the CFL condition
``dt max(|u| + sqrt(3) gamma) <= cfl dx`` (``cfl`` defaults to 0.9 of the scheme's limit) and
made to divide the sampling interval, so that samples fall on steps; if the wave speed grows
during the run, the chunk that would break the limit is redone with a smaller step. A fixed
``dt`` is checked at every step; a violation raises :class:`~cosim.errors.NumericalError` naming the
vessel, the time and the admissible ``dt``. The limits are 1 for the first-order scheme
(paper, `ch:FEM_1D_vessel`) and 1/2 for the second-order one (positivity of the MUSCL
reconstruction, Audusse et al. 2004).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.boundary_conditions import EndCondition, Periodic
from cosim.errors import InputError, NumericalError
from cosim.numerics import codes
from cosim.numerics.ends import end_state
from cosim.numerics.kinetic import SCRATCH_ROWS, max_wave_speed
from cosim.numerics.stepper import advance
from cosim.physics.blood import Blood
from cosim.physics.tube_laws import VEIN, VEIN_EPS, invariant_integral, pressure
from cosim.vessel import Vessel

CFL_LIMIT = {1: 1.0, 2: 0.5}
LIMITERS = {"minmod": codes.LIMITER_MINMOD, "mc": codes.LIMITER_MC}
_END_NAMES = ("inlet (x = 0)", "outlet (x = L)")


@dataclass
class Snapshot:
    A: np.ndarray
    Q: np.ndarray
    end_state: np.ndarray
    diag: np.ndarray
    n: int


class VesselSolver:
    """Steps one vessel with the kinetic scheme of order 1 (the paper's) or 2.

    Parameters: the vessel, the blood, the conditions at ``x = 0`` (``left``) and ``x = L``
    (``right``); ``order`` 1 or 2; ``limiter`` ``"minmod"`` or ``"mc"`` (order 2); ``dt`` [s]
    or None for a CFL-chosen step; ``cfl`` the target Courant number of the chosen step;
    ``t0`` [s]; the initial state as a pressure [Pa] (default: each cell's ``P0``, i.e.
    ``A = A0``) and a flow [m^3/s].
    """

    def __init__(self, vessel: Vessel, blood: Blood, left: EndCondition, right: EndCondition, *,
                 order: int = 2, limiter: str = "minmod", dt: float | None = None,
                 cfl: float | None = None, t0: float = 0.0,
                 initial_pressure: float | np.ndarray | None = None,
                 initial_flow: float | np.ndarray = 0.0):
        if order not in CFL_LIMIT:
            raise InputError("unknown scheme order", key="order", value=order, allowed="1 or 2")
        if limiter not in LIMITERS:
            raise InputError("unknown limiter", key="limiter", value=limiter,
                             allowed=", ".join(LIMITERS))
        periodic = isinstance(left, Periodic) or isinstance(right, Periodic)
        if periodic and not (isinstance(left, Periodic) and isinstance(right, Periodic)):
            raise InputError("a periodic vessel needs Periodic() at both ends", key="boundary")
        if periodic and vessel.inclination != 0.0:
            raise InputError("a periodic vessel must be horizontal", key="inclination",
                             value=vessel.inclination)
        self.vessel, self.blood, self.left, self.right = vessel, blood, left, right
        self.order, self.limiter, self.periodic = order, limiter, periodic
        self.cfl_limit = CFL_LIMIT[order]
        self.cfl = 0.9 * self.cfl_limit if cfl is None else float(cfl)
        if not (0 < self.cfl <= self.cfl_limit):
            raise InputError("CFL number out of range", key="cfl", value=cfl,
                             allowed=f"0 < cfl <= {self.cfl_limit} for order {order}")
        law = vessel.law
        self._law = (law.code, law.A0, law.k, law.P0)
        self._faces = _face_laws(law, periodic)
        gsin = vessel.g_sin
        if gsin != 0.0:  # hydrostatic reconstruction at every face (see cosim.numerics.kinetic)
            self._faces[3][1:vessel.n_cells] = True
        self.fast = order == 1 and gsin == 0.0 and not self._faces[3].any() and not periodic
        n = vessel.n_cells
        P = law.P0 if initial_pressure is None else np.broadcast_to(
            np.asarray(initial_pressure, float), (n,))
        self.A = np.array(law.area(P), dtype=float)
        if np.any(~(self.A > 0)):
            raise InputError("the initial pressure gives a non-positive area",
                             source=f"vessel {vessel.name!r}", key="initial_pressure")
        self.Q = np.array(np.broadcast_to(np.asarray(initial_flow, float), (n,)), dtype=float)
        self._kinds = np.array([left.kind, right.kind], dtype=np.int64)
        self._par = np.array([left.parameters(), right.parameters()])
        self._st = np.array([left.initial_state(), right.initial_state()])
        for e, side in ((0, -1.0), (1, 1.0)):
            i = 0 if e == 0 else n - 1
            u = self.Q[i] / self.A[i]
            self._st[e, codes.ST_WIN] = u - side * invariant_integral(
                law.code, self.A[i], law.A0[i], law.k[i], blood.rho)
        self._S = np.zeros((SCRATCH_ROWS, n + 1))
        self.diag = np.zeros(codes.DIAG_SIZE)
        self.steps_total = 0
        self.dt_changes = 0
        self.t_start = float(t0)
        self.n = 0
        self._series = np.zeros((2, 1))
        self.fixed_dt = dt is not None
        if self.fixed_dt:
            if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
                raise InputError("time step must be positive", key="dt", value=dt,
                                 allowed="> 0 [s]")
            self.dt = float(dt)
            self._check_fixed_dt()
        else:
            self.dt = self.stable_dt()

    # -- time ------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Current time [s] = t_start + n dt."""
        return self.t_start + self.n * self.dt

    def wave_speed(self) -> float:
        """max(|u| + sqrt(3) gamma) over the cells [m/s]."""
        code, A0, K, _ = self._law
        return float(max_wave_speed(self.A, self.Q, code, A0, K, self.blood.rho))

    def stable_dt(self) -> float:
        """The largest step with Courant number ``cfl`` in the current state [s]."""
        return self.cfl * self.vessel.dx / self.wave_speed()

    def set_dt(self, dt: float, *, counted: bool = True):
        """Change the step; time continues from the current ``t``."""
        self.t_start = self.t
        self.n = 0
        self.dt = float(dt)
        self.dt_changes += counted

    def _check_fixed_dt(self):
        adm = self.cfl_limit * self.vessel.dx / self.wave_speed()
        if self.dt > adm:
            raise NumericalError(
                f"dt = {self.dt:.6g} s violates the CFL condition", vessel=self.vessel.name,
                time=self.t, hint=f"the admissible dt is <= {adm:.6g} s (Courant limit "
                f"{self.cfl_limit} of the order-{self.order} scheme, dx = {self.vessel.dx:.6g} m)")

    # -- stepping --------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        return Snapshot(self.A.copy(), self.Q.copy(), self._st.copy(), self.diag.copy(), self.n)

    def restore(self, s: Snapshot):
        self.A[:], self.Q[:], self._st[:], self.diag[:] = s.A, s.Q, s.end_state, s.diag
        self.n = s.n

    def _fill_series(self, m: int):
        if self._series.shape[1] < m + 1:
            self._series = np.zeros((2, m + 1))
        times = self.t_start + (self.n + np.arange(m + 1)) * self.dt
        for e, cond in enumerate((self.left, self.right)):
            if cond.kind in codes.TIME_DEPENDENT:
                self._series[e, :m + 1] = cond.waveform(times)

    def advance(self, m: int):
        """Advance by m steps. Raises NumericalError on failure (state: last good step)."""
        if m <= 0:
            return
        self._fill_series(m)
        code, A0, K, P0 = self._law
        fA0, fK, fP0, fgen = self._faces
        v = self.vessel
        status, k, where, value = advance(
            self.A, self.Q, code, A0, K, P0, fA0, fK, fP0, fgen, self.fast, self.blood.rho,
            self.blood.K_f, v.g_sin, v.dx, self.dt, m, self.order, LIMITERS[self.limiter],
            self.periodic, self.cfl_limit, self._kinds, self._par, self._st, self._series,
            self._S, self.diag)
        self.n += k
        self.steps_total += k
        if status != codes.OK:
            self._raise(status, where, value)

    def _raise(self, status, where, value):
        v = self.vessel
        t_fail = self.t + self.dt
        if status == codes.FAIL_CFL:
            adm = self.cfl_limit * v.dx / value
            raise _CflViolation(
                f"dt = {self.dt:.6g} s violates the CFL condition (max |u| + sqrt3 gamma = "
                f"{value:.4g} m/s)", vessel=v.name, time=self.t,
                hint=f"the admissible dt is <= {adm:.6g} s", admissible=adm)
        if status in (codes.FAIL_AREA, codes.FAIL_EDGE):
            i = max(where, 0)
            A, A0 = self.A[i], v.law.A0[i]
            if status == codes.FAIL_EDGE:
                what = "non-positive reconstructed area"
            elif not np.isfinite(A) or not np.isfinite(self.Q[i]):
                what = "non-finite area or flow (NaN)"
            elif A <= 0:
                what = "negative area"
            elif v.law.code == VEIN and A <= VEIN_EPS * A0:
                what = f"vein collapsed below {VEIN_EPS:g} A0 (outside the range of its tube law)"
            elif v.law.code == VEIN:
                what = "vein distended beyond the range of its tube law (A > 4 A0)"
            else:
                what = "non-positive or non-finite area"
            hint = f"A = {A:.4g} m^2, A0 = {A0:.4g} m^2 in the last good state"
            raise NumericalError(what, vessel=v.name, time=t_fail, position=float(v.x[i]),
                                 hint=hint)
        if status == codes.FAIL_NEWTON:
            cond = (self.left, self.right)[where]
            raise NumericalError(
                f"Newton's method did not converge at the {_END_NAMES[where]} "
                f"({cond.describe()})", vessel=v.name, time=t_fail,
                position=0.0 if where == 0 else v.length)
        raise NumericalError(f"stepper failed with status {status}", vessel=v.name, time=t_fail)

    def advance_chunk(self, m: int):
        """Advance m steps; with an automatic dt, redo the chunk with a smaller step when the
        CFL limit would be broken. Returns the number of steps taken at the final dt."""
        while True:
            snap = self.snapshot()
            try:
                self.advance(m)
                return m
            except _CflViolation as err:
                if self.fixed_dt:
                    raise NumericalError(str(err).split(" in vessel")[0], vessel=self.vessel.name,
                                         time=err.time, hint=err.hint) from None
                self.restore(snap)
                span = m * self.dt
                m = math.ceil(span / (self.cfl * err.admissible / self.cfl_limit))
                self.set_dt(span / m)

    # -- observation -----------------------------------------------------------------------
    def end_states(self):
        """(A, u) at x = 0 and x = L in the current state, from the end conditions."""
        code, A0, K, P0 = self._law
        n = self.vessel.n_cells
        out = []
        if self.periodic:
            a = 0.5 * (self.A[0] + self.A[-1])
            u = 0.5 * (self.Q[0] / self.A[0] + self.Q[-1] / self.A[-1])
            return [(a, u), (a, u)]
        for e, (cond, side, i) in enumerate(((self.left, -1.0, 0), (self.right, 1.0, n - 1))):
            value = float(cond.waveform(np.array([self.t]))[0]) if cond.kind in codes.TIME_DEPENDENT else 0.0
            a, u, _, ok = end_state(cond.kind, side, self.A[i], self.Q[i] / self.A[i], code,
                                    A0[i], K[i], P0[i], self.blood.rho, self._par[e],
                                    self._st[e], value, 0.0)
            if not ok:
                raise NumericalError(f"Newton's method did not converge at the {_END_NAMES[e]}",
                                     vessel=self.vessel.name, time=self.t)
            out.append((a, u))
        return out

    def sample(self, x: np.ndarray):
        """A, Q, u, P [SI] at positions x [m] (linear between cell centres and the ends)."""
        v = self.vessel
        code, A0, K, P0 = self._law
        (al, ul), (ar, ur) = self.end_states()
        xs = np.concatenate(([0.0], v.x, [v.length]))
        A = np.concatenate(([al], self.A, [ar]))
        Q = np.concatenate(([al * ul], self.Q, [ar * ur]))
        P = np.concatenate(([pressure(code, al, A0[0], K[0], P0[0])],
                            _pressures(code, self.A, A0, K, P0),
                            [pressure(code, ar, A0[-1], K[-1], P0[-1])]))
        u = Q / A
        x = np.asarray(x, dtype=float)
        return (np.interp(x, xs, A), np.interp(x, xs, Q), np.interp(x, xs, u), np.interp(x, xs, P))

    def pressures(self) -> np.ndarray:
        code, A0, K, P0 = self._law
        return _pressures(code, self.A, A0, K, P0)

    def volume(self) -> float:
        """Blood volume in the vessel [m^3]."""
        return float(self.A.sum() * self.vessel.dx)

    @property
    def capacitor_pressures(self):
        """P_C [Pa] of RCR ends (None for other kinds), at x = 0 and x = L."""
        return [float(self._st[e, codes.ST_PC]) if k == codes.END_RCR else None
                for e, k in enumerate(self._kinds)]

    def counters(self) -> dict:
        return {
            "steps": int(self.steps_total),
            "dt": self.dt,
            "dt_changes": int(self.dt_changes),
            "max_courant": float(self.diag[codes.DIAG_COURANT]),
            "newton_iterations": int(self.diag[codes.DIAG_NEWTON]),
            "newton_max_iterations": int(self.diag[codes.DIAG_NEWTON_MAX]),
            "volume_in_at_x0_m3": float(self.diag[codes.DIAG_VOL_LEFT]),
            "volume_out_at_L_m3": float(self.diag[codes.DIAG_VOL_RIGHT]),
        }


class _CflViolation(NumericalError):
    def __init__(self, what, *, vessel, time, hint, admissible):
        super().__init__(what, vessel=vessel, time=time, hint=hint)
        self.hint, self.admissible = hint, admissible


def _pressures(code, A, A0, K, P0):
    if code == 0:
        return P0 + K * (np.sqrt(A) - np.sqrt(A0))
    a = A / A0
    return P0 + K * (a**10 - a**-1.5)


def _face_laws(law, periodic: bool):
    """Face laws of the hydrostatic reconstruction: face j between cells j-1 and j; for a
    periodic vessel face 0 joins cell n-1 to cell 0. Returns (A0*, k*, P0*, general flag)."""
    n = len(law)
    fA0 = np.zeros(n + 1)
    fK = np.zeros(n + 1)
    fP0 = np.zeros(n + 1)
    fgen = np.zeros(n + 1, dtype=np.bool_)
    left = np.arange(n + 1) - 1
    right = np.arange(n + 1)
    left[0] = n - 1
    right[n] = 0
    idx = np.arange(0 if periodic else 1, n if periodic else n)
    L, R = left[idx], right[idx]
    fA0[idx] = np.minimum(law.A0[L], law.A0[R])
    fK[idx] = np.maximum(law.k[L], law.k[R])
    fP0[idx] = np.maximum(law.P0[L], law.P0[R])
    fgen[idx] = ((law.A0[L] != law.A0[R]) | (law.k[L] != law.k[R]) | (law.P0[L] != law.P0[R]))
    return fA0, fK, fP0, fgen
