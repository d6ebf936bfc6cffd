"""A run's numbers do not depend on the wall time: chunks (the unit of a CFL redo) are sized by
the run alone; the wall-time pieces inside a chunk only decide when progress is reported and
interrupts are seen."""

import math
from pathlib import Path

import numpy as np

from cosim.model.boundary_conditions import RCR, Flow, PeriodicTable
from cosim.model.components import Component, FMUComponent, Port
from cosim.model.components.library import model_fmu
from cosim.solve.observers import Probe, StopAfterCycles
from cosim.physics import Blood
from cosim.solve.run_loop import run
from cosim.solve.solver import VesselSolver
from cosim.model.vessel import Vessel

REPO = Path(__file__).resolve().parents[2]


def _run(outlet, chunk_seconds):
    v = Vessel.artery("carotid", 0.126, 1e-3, math.pi * 2.6485e-3**2, E=700e3, h0=0.24e-3)
    inflow = PeriodicTable.from_file(REPO / "scenarios" / "data" / "cca_inlet.dat")
    s = VesselSolver(v, Blood(rho=1060, mu=4e-3, profile_order=2), Flow(inflow), outlet,
                     order=2, limiter="mc")
    res = run(s, probes=[Probe("end", 0.126)], stop=StopAfterCycles(inflow.period, 2),
              sample_interval=1e-3, period=inflow.period, chunk_seconds=chunk_seconds)
    return s, res


def test_results_do_not_depend_on_the_wall_time_pieces():
    """The automatic step is redone once in this run (the wave speed grows past the first
    step's CFL limit); tiny pieces (1 ms of wall time) and large ones give the same steps and
    the same samples, bit for bit, with a native and with an FMU terminal."""
    pars = dict(R_p=2.4875e8, R_d=1.8697e9, C=1.7529e-10)
    for make in (lambda: RCR(**pars),
                 lambda: Port(Component(FMUComponent(model_fmu("Cosim.Terminals.RCR"), "rcr",
                                                     pars)), flow="Q_in", pressure="P_in")):
        s1, r1 = _run(make(), 0.25)
        s2, r2 = _run(make(), 0.001)
        assert s1.dt_changes >= 1 and s1.dt_changes == s2.dt_changes
        assert s1.steps_total == s2.steps_total
        np.testing.assert_array_equal(r1.series.values("P"), r2.series.values("P"))
        if r1.components is not None:
            np.testing.assert_array_equal(r1.components.values("rcr.P_in"),
                                          r2.components.values("rcr.P_in"))


def test_a_scenario_makes_new_run_objects_for_every_run():
    """One scenario, two runs: each has its own stopping rule (the second does not inherit the
    first one's history and verdict) and the notes do not pile up."""
    from cosim.io import loader
    scen = loader.load(REPO / "scenarios" / "openbf" / "boileau2015" / "cca" / "cca.yaml")
    reports, notes = [], []
    for _ in range(2):
        s = scen.solver(terminals="native")
        stop = scen.stop
        res = run(s, probes=scen.probes(), stop=stop, sample_interval=scen.sample_interval,
                  period=scen.period)
        reports.append((res.stop.reason, res.stop.report()["periodic_state_reached"]))
        notes.append(list(scen.notes))
    assert reports[0] == reports[1] and reports[0][1] is True
    assert notes[0] == notes[1]
    assert scen.stop is not scen.stop
