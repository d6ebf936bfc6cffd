"""The lagged (explicit) exchange: first order in dt on the shipped scenarios, also for FMUs
that cannot save their state; such FMUs are never asked for their state."""

import math

import numpy as np
import pytest

from cosim.io import scenario
from cosim.io.yaml_file import read_yaml
from cosim.solve.master import ComponentError

from coupling_helpers import RCR_CCA, REPO, build_pythonfmu, cca_solver, rcr_port


def _port_output(path, interface, dt, name, cycles=1.0, every=1e-3):
    """The port output ``name`` of the scenario's component every ``every`` seconds over
    ``cycles`` cycles from the scenario's own initial state, with a fixed step ``dt``."""
    data = read_yaml(path)
    data.setdefault("numerics", {}).update(interface=interface, dt=f"{dt!r} s")
    scen = scenario.from_data(path, data)
    s = scen.solver()
    m = int(round(every / dt))
    out = []
    for _ in range(int(round(cycles * scen.period / every))):
        s.advance(m)
        out.append(s.components[0].fmu.get(name))
    return np.array(out)


@pytest.mark.parametrize("name, steps, output", [
    ("single_artery_cca.yaml", 12100, "P_in"),
    ("paper_abdominal_aorta_hepatic.yaml", 9600, "P_in"),
    ("paper_abdominal_aorta_liver.yaml", 9600, "Q_a"),     # a pressure port (PORT_Q)
])
def test_lagged_exchange_is_first_order_on_the_shipped_scenarios(name, steps, output):
    """The scenario's own FMU (the RCR terminal; the liver), one cycle from its warm start, the
    step (about the automatic one, Courant 0.9) halved three times: the lagged port output
    differs from the implicit one by O(dt), the difference halving each time. (Before the
    lagged exchange used the FMU's feedthrough, on the CCA it differed by 170-230 % of the
    pulse pressure at every step.)"""
    path = REPO / "scenarios" / name
    period = scenario.from_data(path, read_yaml(path)).period
    diffs = []
    for k in range(4):
        dt = period / steps / 2**k
        imp = _port_output(path, "implicit", dt, output)
        lag = _port_output(path, "lagged", dt, output)
        diffs.append(np.max(np.abs(lag - imp)) / (imp.max() - imp.min()))
    ratios = [diffs[k] / diffs[k + 1] for k in range(3)]
    assert diffs[0] < 1e-3, diffs
    assert all(1.8 < r < 2.2 for r in ratios), (diffs, ratios)


@pytest.fixture(scope="module")
def stateless_fmu(tmp_path_factory):
    pytest.importorskip("pythonfmu")
    return build_pythonfmu("StatelessRCR", tmp_path_factory.mktemp("stateless"), state=False)


def _state_calls(solver):
    fmu = solver.components[0].fmu
    return fmu.instance.raw.getInteger([fmu.variables["state_calls"].vr])[0]


def test_an_fmu_without_state_is_accurate_in_the_lagged_exchange(stateless_fmu):
    """A pythonfmu RCR that cannot save its state and has no directional derivative: its
    feedthrough is measured once at the start by restarting it (no state call); the lagged
    run then converges to the implicit run of cosim's RCR FMU at first order."""
    T = 0.3
    diffs = []
    for dt in (8e-5, 4e-5, 2e-5):
        n = int(round(T / dt))
        imp = cca_solver(rcr_port(), dt=dt, dx=4e-3)
        lag = cca_solver(rcr_port(path=stateless_fmu, name="st", **RCR_CCA), dt=dt, dx=4e-3,
                         interface="lagged")
        imp.advance(n)
        lag.advance(n)
        assert not lag.components[0].fmu.can_state
        assert not lag.components[0].fmu.has_derivatives
        assert lag.ports.end_num[1, 2] == pytest.approx(RCR_CCA["R_p"], rel=1e-4)   # NUM_D
        diffs.append(np.max(np.abs(lag.Q - imp.Q)) / np.max(np.abs(imp.Q)))
        assert _state_calls(lag) == 0
    orders = [math.log2(diffs[k] / diffs[k + 1]) for k in range(2)]
    assert diffs[0] < 1e-3 and all(0.85 < p < 1.2 for p in orders), (diffs, orders)


def test_an_fmu_without_state_is_never_asked_for_it(stateless_fmu):
    """Chunks snapshot the FMU states for a possible redo; an FMU that declares
    canGetAndSetFMUstate="false" is left out (it counts the calls it gets: none), and a chunk
    that must be redone is refused with a message naming it, not redone with a stale FMU."""
    s = cca_solver(rcr_port(path=stateless_fmu, name="st", **RCR_CCA), interface="lagged",
                   cfl=0.8)
    for _ in range(3):
        s.advance_chunk(200)
    assert _state_calls(s) == 0
    assert s.counters()["components"]["st"]["rollbacks"] == 0
    from test_interface import _fail_once_midway
    _fail_once_midway(s)
    with pytest.raises(ComponentError, match=r"must be redone .* component 'st' "
                       r"\(StatelessRCR.fmu\) cannot save and restore its FMU state.*numerics.dt"):
        s.advance_chunk(200)
    assert _state_calls(s) == 0
