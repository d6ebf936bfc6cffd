"""The three-lobe liver FMU at the hepatic artery (Algorithm 3's setting): the vessel gives the
pressure P_a, the liver returns its inflow Q_a; partial hepatectomy."""

import numpy as np
import pytest

from cosim.io import loader
from cosim.solve.run_loop import run

from coupling_helpers import REPO

LIVER = REPO / "scenarios" / "paper_abdominal_aorta_liver.yaml"


@pytest.fixture(scope="module")
def liver_run():
    scen = loader.load(LIVER)
    solver = scen.solver()
    res = run(solver, probes=scen.probes(), stop=scen.stop, sample_interval=scen.sample_interval,
              period=scen.period)
    return scen, solver, res


def test_the_liver_is_joined_by_its_pressure_and_returns_its_inflow(liver_run):
    scen, solver, res = liver_run
    assert res.stop.converged
    liver = scen.components["liver"]
    port = liver.ports[0]
    assert (port.input.name, port.output.name) == ("P_a", "Q_a")
    c = solver.counters()["components"]["liver"]
    assert c["steps"] == solver.steps_total and c["interface_max_iterations"] <= 3


def test_vessel_outlet_flow_equals_the_livers_inflow_at_every_sample(liver_run):
    """At every sample the flow out of the hepatic artery is the liver's Q_a, and the
    pressure there its P_a (within the FMU's held input over the step: the liver's input is the
    mean of the two stage pressures, the vessel end is sampled at the end of the step)."""
    scen, solver, res = liver_run
    q_end = res.probe("hepatic_artery@x4")["Q"]
    p_end = res.probe("hepatic_artery@x4")["P"]
    comp = res.components
    q_a, p_a = comp.values("liver.Q_a"), comp.values("liver.P_a")
    assert len(q_a) == len(q_end)
    # Q_a responds to P_a with the feedthrough 1/R_ha: the vessel's end state sits on that line
    r_ha = scen.components["liver"].parameter("R_ha")
    np.testing.assert_allclose(q_end, q_a + (p_end - p_a) / r_ha, rtol=0, atol=1e-9 * np.ptp(q_end))
    assert np.max(np.abs(p_end - p_a)) < 1e-2 * np.ptp(p_end)


def test_liver_mass_balance_over_a_periodic_cycle(liver_run):
    """Over the last (periodic) cycle, mean Q_v = mean (Q_a + Q_pv) within 1e-6."""
    scen, solver, res = liver_run
    sl = res.last_cycle()
    comp = res.components
    t = comp.t[sl]
    mean = {k: np.trapezoid(comp.values(f"liver.{k}")[sl], t) / (t[-1] - t[0])
            for k in ("Q_a", "Q_pv", "Q_v")}
    assert mean["Q_v"] == pytest.approx(mean["Q_a"] + mean["Q_pv"], rel=1e-6)
    assert 2e-6 < mean["Q_a"] < 1e-5        # 0.12-0.6 l/min through the hepatic artery
    assert mean["Q_pv"] > 2 * mean["Q_a"]   # the portal vein carries most of the inflow


def test_partial_hepatectomy_lowers_hepatic_artery_and_portal_flow():
    """One and two lobes resected: the remnant's resistances grow as 1.5 kg / mass, so the
    hepatic-artery and portal flows fall and the hepatic-artery pressure rises."""
    out = {}
    for name, path in (("intact", LIVER),
                       ("one", REPO / "scenarios/hepatectomy/one_lobe_resected.yaml"),
                       ("two", REPO / "scenarios/hepatectomy/two_lobes_resected.yaml")):
        scen = loader.load(path)
        res = run(scen.solver(), probes=scen.probes(), stop=scen.stop,
                  sample_interval=scen.sample_interval, period=scen.period)
        sl = res.last_cycle()
        out[name] = (res.components.values("liver.Q_a")[sl].mean(),
                     res.components.values("liver.Q_pv")[sl].mean(),
                     res.probe("hepatic_artery@x4")["P"][sl].mean())
    assert out["intact"][0] > out["one"][0] > out["two"][0]
    assert out["intact"][1] > out["one"][1] > out["two"][1]
    assert out["intact"][2] < out["one"][2] < out["two"][2]
    # the remnant's portal flow scales with its mass (the pressures are held)
    assert out["one"][1] / out["intact"][1] == pytest.approx(0.6 / 1.5, rel=0.05)
