"""Bad input gives one clear error (what, where, the value, what is allowed)."""

import math

import numpy as np
import pytest

from cosim.model.boundary_conditions import RCR, Closed, Flow, NonReflecting, PeriodicTable, Pressure
from cosim.core.errors import InputError, NumericalError
from cosim.physics.blood import Blood
from cosim.solve.solver import VesselSolver
from cosim.model.vessel import Vessel

BLOOD = Blood()
A0 = math.pi * 0.004**2


@pytest.mark.parametrize("kwargs,match", [
    (dict(length=0.0), "length must be a positive"),
    (dict(length=-1.0), "length must be a positive"),
    (dict(dx=0.0), "dx must be a positive"),
    (dict(dx=float("nan")), "dx must be a positive"),
    (dict(dx=0.5), "dx is larger than the vessel"),
    (dict(A0=-1e-5), "reference area must be positive"),
    (dict(A0=lambda x: 1e-5 - x), "reference area must be positive"),
    (dict(beta=0.0), "beta must be positive"),
])
def test_bad_artery(kwargs, match):
    args = dict(name="radial", length=0.2, dx=1e-3, A0=A0, beta=5e6)
    args.update(kwargs)
    with pytest.raises(InputError, match=match) as err:
        Vessel.artery(**args)
    assert "radial" in str(err.value)


def test_bad_vein():
    with pytest.raises(InputError, match="K must be positive"):
        Vessel.vein("ivc", 0.2, 1e-3, A0, -3.0)


def test_bad_dt_and_cfl_violation():
    v = Vessel.artery("radial", 0.2, 1e-3, A0, 5e6)
    with pytest.raises(InputError, match="time step must be positive"):
        VesselSolver(v, BLOOD, Flow(1e-6), RCR(1e8, 1e9, 1e-10), dt=-1e-4)
    with pytest.raises(NumericalError) as err:
        VesselSolver(v, BLOOD, Flow(1e-6), RCR(1e8, 1e9, 1e-10), order=1, dt=1e-3)
    msg = str(err.value)
    assert "radial" in msg and "admissible dt is <=" in msg and "1e-3" not in msg
    adm = float(msg.split("admissible dt is <= ")[1].split(" s")[0])
    VesselSolver(v, BLOOD, Flow(1e-6), RCR(1e8, 1e9, 1e-10), order=1, dt=adm * 0.999)


def test_cfl_violation_during_a_run_with_fixed_dt():
    """The wave speed grows with pressure: a fixed dt that was fine at rest breaks later."""
    v = Vessel.artery("radial", 0.1, 1e-3, A0, 5e6)
    s0 = VesselSolver(v, BLOOD, Flow(1e-6), Closed(), order=1)
    dt = 0.99 * s0.cfl_limit / s0.wave_rates().max()
    s = VesselSolver(v, BLOOD, Flow(3e-4), Closed(), order=1, dt=dt)
    with pytest.raises(NumericalError, match=r"violates the CFL condition.*in vessel 'radial'.*"
                                             r"admissible dt is <="):
        for _ in range(100):
            s.advance_chunk(100)


def test_automatic_dt_adapts_instead_of_failing():
    v = Vessel.artery("radial", 0.1, 1e-3, A0, 5e6)
    s = VesselSolver(v, BLOOD, Flow(3e-4), Closed(), order=1)
    for _ in range(50):
        s.advance_chunk(100)
    assert s.dt_changes >= 1 and s.counters()["max_courant"] <= 1.0


@pytest.mark.parametrize("t,v,match", [
    ([0, 0.5, 1.0], [1.0, 2.0, 3.0], "not periodic"),
    ([0, 0.6, 0.5, 1.0], [1.0, 2.0, 2.0, 1.0], "not strictly increasing at row 3"),
    ([0, 0.5, 1.0], [1.0, np.nan, 1.0], "value in row 2 is not a number"),
])
def test_bad_inflow_table(t, v, match):
    with pytest.raises(InputError, match=match):
        PeriodicTable(t, v, source="inflow.csv")


def test_bad_inflow_file(tmp_path):
    f = tmp_path / "q.csv"
    f.write_text("0 1\n0.5 abc\n1 1\n")
    with pytest.raises(InputError, match="q.csv.*cannot read"):
        PeriodicTable.from_file(f)
    with pytest.raises(InputError, match="not found"):
        PeriodicTable.from_file(tmp_path / "missing.csv")


def test_arteries_do_not_go_negative_the_kinetic_scheme_keeps_areas_positive():
    """Two streams moving apart at six times the wave speed nearly empty the vessel; the
    kinetic scheme keeps the area positive (Audusse et al.) instead of failing."""
    v = Vessel.artery("femoral", 0.2, 1e-3, A0, 5e6)
    c0 = math.sqrt(5e6 * math.sqrt(A0) / (2 * BLOOD.rho))
    u = np.where(v.x < 0.1, -6 * c0, 6 * c0)
    s = VesselSolver(v, BLOOD, NonReflecting(), NonReflecting(), order=1, initial_flow=A0 * u,
                     cfl=0.2)
    s.advance_chunk(3000)
    assert 0 < s.A.min() < 1e-3 * A0


def test_collapse_stops_with_vessel_position_and_time():
    """The same in a vein leaves its tube law's range (A < 0.1 A0): the run stops and says where."""
    v = Vessel.vein("jugular", 0.2, 1e-3, 1e-4, 50.0)
    c0 = math.sqrt(11.5 * 50.0 / BLOOD.rho)
    u = np.where(v.x < 0.1, -3 * c0, 3 * c0)
    s = VesselSolver(v, BLOOD, NonReflecting(), NonReflecting(), order=1, initial_flow=1e-4 * u)
    with pytest.raises(NumericalError) as err:
        s.advance_chunk(3000)
    msg = str(err.value)
    assert "vein collapsed below 0.1 A0" in msg and "jugular" in msg
    assert "x = " in msg and "t = " in msg
    assert err.value.position is not None and abs(err.value.position - 0.1) < 0.02


def test_newton_failure_names_the_end():
    """A suction far beyond what the vessel can carry has no subcritical end state."""
    v = Vessel.artery("radial", 0.1, 1e-3, A0, 5e6)
    s = VesselSolver(v, BLOOD, Flow(-5e-2), Pressure(0.0), order=1)
    with pytest.raises(NumericalError) as err:
        s.advance_chunk(10)
    msg = str(err.value)
    assert "Newton" in msg and "inlet (x = 0)" in msg and "radial" in msg and "t = " in msg


def test_second_order_positivity_loss_is_redone_at_a_safe_courant_number():
    """A violent inflow step (3 l/s into a 2 mm radial artery at rest): at Courant 0.8 the
    second-order scheme loses positivity in the first step. A fixed dt stops with a clear
    error; an automatic dt redoes the chunk at Courant 0.45 and carries on."""
    v = Vessel.artery("radial", 0.05, 2.5e-3, math.pi * 0.002**2, E=4e5, h0=4e-4)
    rcr = RCR(6.7e7, 5.3e8, 7.5e-11)
    probe = VesselSolver(v, BLOOD, Flow(3e-3), rcr, order=2)
    dt = 0.8 / probe.wave_rates().max()
    fixed = VesselSolver(v, BLOOD, Flow(3e-3), rcr, order=2, dt=dt)
    with pytest.raises(NumericalError, match="radial.*x = .*t = "):
        fixed.advance_chunk(10)
    auto = VesselSolver(v, BLOOD, Flow(3e-3), rcr, order=2, cfl=0.8)
    try:
        auto.advance_chunk(10)
    except NumericalError as err:  # the flow may still be too strong for the vessel: then the
        assert "radial" in str(err)  # error must come after the retry at the safe Courant number
    assert auto.cfl == pytest.approx(0.45)
