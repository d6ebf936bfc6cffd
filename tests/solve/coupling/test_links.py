"""An input taken from another component's output (a Link): Jacobi exchange between FMUs,
the same in the compiled loop and in its Python twin."""

import numpy as np

from cosim.io import loader
from cosim.solve.master_reference import PythonMaster
from cosim.solve.run_loop import run

from coupling_helpers import REPO

# the hepatic network with abdominal aorta B ending in an RCR FMU whose pressure drives the
# liver's hepatic-vein side: a test of the mechanism, not a physiological model
LINKED = (REPO / "scenarios" / "paper_abdominal_aorta_liver.yaml").read_text().replace(
    "  t: {type: nonreflecting}",
    "  t: {type: component, component: aorta_b}").replace(
    "    inputs: {P_pv: 7.5 mmHg, P_v: 3.4 mmHg}",
    "    inputs: {P_pv: 90 mmHg, P_v: {from: aorta_b.P_in}}\n"
    "  aorta_b:\n    fmu: Cosim.Terminals.RCR\n"
    "    parameters: {R_p: 1e7 Pa*s/m^3, R_d: 1.5e8 Pa*s/m^3, C: 1e-8 m^3/Pa}").replace(
    "  periodic: {tolerance: 1e-3, max_cycles: 40}", "  t_end: 0.4 s")


def test_linked_input_follows_the_source_output_one_step_behind(tmp_path):
    path = tmp_path / "linked.yaml"
    path.write_text(LINKED)
    scen = loader.load(path)
    solver = scen.solver()
    res = run(solver, probes=scen.probes(), stop=scen.stop, sample_interval=scen.sample_interval)
    p_v = res.components.values("liver.P_v")
    p_b = res.components.values("aorta_b.P_in")
    assert np.ptp(p_v) > 1000.0                        # it follows a varying pressure
    # the input is the source's output at the start of the step: within one step's change
    step_change = np.max(np.abs(np.diff(p_b))) / (scen.sample_interval / solver.dt)
    assert np.max(np.abs(p_v[1:] - p_b[1:])) <= 2 * step_change + 1e-9


def test_links_in_the_compiled_loop_equal_the_python_twin(tmp_path):
    path = tmp_path / "linked.yaml"
    path.write_text(LINKED)
    a = loader.load(path).solver()
    b = loader.load(path).solver()
    a.set_dt(a.dt * 0.9)
    b.set_dt(b.dt * 0.9)
    a.advance(300)
    twin = PythonMaster(b)
    for _ in range(300):
        twin.step()
    np.testing.assert_allclose(a.Q, b.Q, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(a.A, b.A, rtol=1e-12)
