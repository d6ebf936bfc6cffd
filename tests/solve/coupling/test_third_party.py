"""A third-party FMU: an RCR written with pythonfmu (FMI 2.0 CS, built in the test, no
directional derivatives) in place of cosim's own, from Python and from a scenario file."""

import shutil

import numpy as np
import pytest

from cosim.io import loader
from cosim.core.errors import InputError
from cosim.solve.run_loop import run

from coupling_helpers import REPO, RCR_CCA, build_pythonfmu, cca_solver, native_rcr, rcr_port

pytest.importorskip("pythonfmu")


@pytest.fixture(scope="module")
def third_party_fmu(tmp_path_factory):
    return build_pythonfmu("ThirdPartyRCR", tmp_path_factory.mktemp("pythonfmu"))


def test_pythonfmu_rcr_gives_the_native_waveforms(third_party_fmu):
    """Its do_step integrates exactly for the held input, as ours does: the waveforms agree
    to round-off; without directional derivatives the feedthrough comes from a secant."""
    a = cca_solver(native_rcr(), dt=1e-4)
    b = cca_solver(rcr_port(path=third_party_fmu, name="third", **RCR_CCA), dt=1e-4)
    assert not b.components[0].fmu.has_derivatives
    a.advance(2000)
    b.advance(2000)
    assert np.max(np.abs(a.Q - b.Q)) / np.max(np.abs(a.Q)) < 1e-9
    c = b.counters()["components"]["third"]
    assert c["steps"] == 2000 and c["model"] == "ThirdPartyRCR"


SCENARIO = """
name: carotid with an RCR outlet
blood: {rho: 1060 kg/m^3, mu: 4 mPa*s, profile_order: 2}
vessels:
  - {name: cca, length: 126 mm, radius: 2.6485 mm, E: 700 kPa, h0: 0.24 mm, dx: 2 mm}
inlet: {type: flow, flow: {table: cca_inlet.dat, unit: m^3/s}}
OUTLET
components:
  rcr:
    fmu: ThirdPartyRCR.fmu
    parameters: {R_p: 2.4875e8, R_d: 1.8697e9, C: 1.7529e-10}   # it declares no units
run: {initial_state: rest, t_end: 0.4 s, sample_interval: 1 ms}
"""
NATIVE = "outlet: {type: rcr, R_p: 2.4875e8 Pa*s/m^3, R_d: 1.8697e9 Pa*s/m^3, C: 1.7529e-10 m^3/Pa}"
SWAPPED = "outlet: {type: component, component: rcr, flow: Q_in, pressure: P_in}"


def test_a_scenario_swaps_in_the_third_party_fmu_by_path(third_party_fmu, tmp_path):
    """The outlet swapped for the pythonfmu RCR (a path relative to the scenario file, its
    parameters with units) is a one-line change; it runs as cosim's own RCR FMU does."""
    shutil.copy(third_party_fmu, tmp_path / "ThirdPartyRCR.fmu")
    shutil.copy(REPO / "scenarios" / "data" / "cca_inlet.dat", tmp_path / "cca_inlet.dat")
    (tmp_path / "native.yaml").write_text(
        SCENARIO.replace("OUTLET", NATIVE).split("components:")[0]
        + "run: {initial_state: rest, t_end: 0.4 s, sample_interval: 1 ms}\n")
    (tmp_path / "third.yaml").write_text(SCENARIO.replace("OUTLET", SWAPPED))
    P = []
    for name in ("native", "third"):
        sc = loader.load(tmp_path / f"{name}.yaml")
        s = sc.solver()
        res = run(s, probes=sc.probes(), stop=sc.stop, sample_interval=sc.sample_interval,
                  period=sc.period)
        P.append(res.series.values("P"))
    assert s.counters()["components"]["rcr"]["model"] == "ThirdPartyRCR"
    # an FMU without units cannot check a value with a unit: refused, not guessed
    (tmp_path / "units.yaml").write_text(SCENARIO.replace("OUTLET", SWAPPED).replace(
        "R_p: 2.4875e8,", "R_p: 2.4875e8 Pa*s/m^3,"))
    with pytest.raises(InputError, match="R_p.*declares no unit"):
        loader.load(tmp_path / "units.yaml")
    assert np.max(np.abs(P[0] - P[1])) / np.ptp(P[0]) < 1e-9
