"""FMU terminals give the native terminals' waveforms (same equations, same steps)."""

import numpy as np
import pytest

from cosim.io import loader
from cosim.solve.observers import StopAfterCycles
from cosim.solve.run_loop import run

from coupling_helpers import REPO, cca_solver, native_rcr, rcr_port

CASES = REPO / "scenarios" / "openbf" / "boileau2015"


def _run(scen, terminals, cycles=1):
    solver = scen.solver(terminals=terminals)
    res = run(solver, probes=scen.probes(), stop=StopAfterCycles(scen.period, cycles),
              sample_interval=scen.sample_interval, period=scen.period)
    return solver, res


@pytest.mark.parametrize("case", ["cca", "uta", "ibif"])
def test_fmu_terminals_match_native_terminals_at_every_output_point(case):
    """openBF's networks, one cardiac cycle from the warm start: every probe (5 per vessel),
    every sample, P, Q, A and u agree within 1e-6 of each quantity's range."""
    scen = loader.load(CASES / case / f"{case}.yaml")
    s_nat, nat = _run(scen, "native")
    s_fmu, fmu = _run(scen, "fmu")
    assert not s_nat.components and len(s_fmu.components) >= 1
    assert nat.series.n == fmu.series.n
    np.testing.assert_array_equal(nat.series.t, fmu.series.t)
    for q in ("P", "Q", "A", "u"):
        a, b = nat.series.values(q), fmu.series.values(q)
        rel = np.max(np.abs(a - b)) / np.ptp(a)
        assert rel < 1e-6, (q, rel)
    counters = s_fmu.counters()["components"]
    for name, c in counters.items():
        assert c["steps"] == s_fmu.steps_total, name        # one communication step per step
        assert c["model"] == "Cosim.Terminals.RCR"
        assert c["interface_max_iterations"] <= 3


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
@pytest.mark.parametrize("order", [1, 2])
def test_rcr_fmu_equals_native_rcr_to_round_off(fmi, order):
    a = cca_solver(native_rcr(), order=order, dt=1e-4)
    b = cca_solver(rcr_port(fmi), order=order, dt=1e-4)
    a.advance(3000)
    b.advance(3000)
    assert np.max(np.abs(a.Q - b.Q)) / np.max(np.abs(a.Q)) < 1e-11
    assert np.max(np.abs(a.A - b.A)) / np.max(a.A) < 1e-12
    # the volume that left the vessel is the volume the terminal received (conservation)
    assert b.vol[1] == pytest.approx(a.vol[1], rel=1e-11)


def test_terminals_native_is_the_other_choice_and_the_summary_says_which():
    scen = loader.load(CASES / "cca" / "cca.yaml")
    s = scen.solver(terminals="native")
    assert "components" not in s.counters()
    s = scen.solver()
    c = s.counters()["components"]
    assert list(c) == ["terminal 2"] and c["terminal 2"]["fmu"] == "Cosim_Terminals_RCR.fmu"


def test_fmu_instances_are_reset_and_reused_between_runs_of_a_scenario():
    """A second run of the same scenario reuses (resets) the FMU instances and gives the same
    numbers; its stopping rule is new (its history starts empty)."""
    scen = loader.load(REPO / "scenarios" / "single_artery_cca.yaml")
    s1, r1 = _run(scen, "fmu")
    inst = s1.components[0].fmu.instance
    s2, r2 = _run(scen, "fmu")
    assert s2.components[0].fmu.instance is inst
    np.testing.assert_array_equal(r1.series.values("P"), r2.series.values("P"))
    assert r1.stop is not r2.stop


def test_every_end_condition_kind_is_documented_and_known_to_the_warm_start():
    """The end-condition records (cosim.model.end_kinds.RECORDS) are the one list: every
    scenario kind is in the format reference, and an unknown kernel code is an error, not a
    closed end."""
    from cosim.model.boundary_conditions import EndCondition, Flow
    from cosim.core.errors import InputError
    from cosim.solve.initial_state import apply_mean_flow_state
    from cosim.model.end_kinds import scenario_kinds
    from cosim.solve.solver import VesselSolver
    from coupling_helpers import BLOOD, carotid
    doc = (REPO / "docs" / "scenario-format.md").read_text()
    for k in scenario_kinds():
        assert f"| `{k.name}` |" in doc, k.name

    class Unknown(EndCondition):
        kind = 99
    s = VesselSolver(carotid(), BLOOD, Flow(1e-6), Unknown())
    with pytest.raises(InputError, match="warm start does not know"):
        apply_mean_flow_state(s)
    from cosim.core.errors import NumericalError
    with pytest.raises(NumericalError, match="Newton"):
        s.advance(1)
    assert np.isfinite(s.A).all()                 # the state is the last good one
