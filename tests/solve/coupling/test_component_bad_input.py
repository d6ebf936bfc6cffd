"""Bad components: each gives one clear message before the run (or, for an FMU that fails
while stepping, an error naming the FMU, the call, the time and its log, with what was computed
until then kept)."""

import shutil
import zipfile

import pytest

from cosim.core import resources
from cosim.core.errors import InputError
from cosim.io import loader
from cosim.solve.master import ComponentError
from cosim.solve.observers import Probe, StopAtTime
from cosim.solve.run_loop import run

from coupling_helpers import build_pythonfmu, cca_solver, rcr_port

RCR_FMU = resources.fmu_file("Cosim.Terminals.RCR")

BASE = """
name: hepatic artery into a component
blood: {rho: 1060 kg/m^3, mu: 4 mPa*s}
vessels:
  - {name: ha, length: 5 cm, radius: 2.2 mm, beta: 2.66e7 Pa/m, dx: 2.5 mm}
inlet: {type: flow, flow: 5 ml/s}
outlet: OUTLET
components:
  COMPONENTS
run: {initial_state: rest, t_end: 0.01 s, sample_interval: 1 ms}
"""
LIVER = "liver: {fmu: Cosim.Organs.Liver, inputs: {P_pv: 7.5 mmHg, P_v: 3.4 mmHg}}"


def _load(tmp_path, outlet="{type: component, component: liver}", components=LIVER):
    path = tmp_path / "s.yaml"
    path.write_text(BASE.replace("OUTLET", outlet).replace("COMPONENTS", components))
    return loader.load(path)


def _fails(tmp_path, match, **kw):
    with pytest.raises(InputError, match=match) as err:
        _load(tmp_path, **kw)
    assert str(tmp_path / "s.yaml") in str(err.value)
    return str(err.value)


def test_the_good_scenario_runs(tmp_path):
    sc = _load(tmp_path)
    res = run(sc.solver(), probes=sc.probes(), stop=sc.stop, sample_interval=1e-3)
    assert res.components.values("liver.Q_a")[-1] > 0


def test_missing_fmu_file(tmp_path):
    _fails(tmp_path, r"nope\.fmu.*file not found", components="liver: {fmu: nope.fmu}")


def test_unknown_model_name(tmp_path):
    _fails(tmp_path, "Cosim.Organs.Spleen is not built",
           components="liver: {fmu: Cosim.Organs.Spleen}")


def test_not_a_zip(tmp_path):
    (tmp_path / "bad.fmu").write_text("this is not a zip")
    _fails(tmp_path, "not a zip archive", components="liver: {fmu: bad.fmu}")


def _rewrite(src, dst, rename=None, extra=None):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            name = rename(item.filename) if rename else item.filename
            if name:
                zout.writestr(name, zin.read(item.filename))
        for name, data in (extra or {}).items():
            if name not in zout.namelist():
                zout.writestr(name, data)


def test_no_binary_for_this_platform_lists_the_ones_it_has(tmp_path):
    # an FMU that ships Windows (and maybe other) binaries but none for x86-64 Linux
    _rewrite(RCR_FMU, tmp_path / "win.fmu",
             rename=lambda n: None if n.startswith("binaries/linux64/") else n,
             extra={"binaries/win64/Cosim_Terminals_RCR.dll": b"MZ"})
    msg = _fails(tmp_path, "no binary for this platform", outlet="{type: component, component: r}",
                 components="r: {fmu: win.fmu}")
    assert "win64" in msg and "linux64" in msg


@pytest.mark.parametrize("bad", ["../evil.txt", "/etc/evil.txt", "binaries/../../evil.txt"])
def test_unsafe_archive_paths_are_refused_before_extraction(tmp_path, bad):
    _rewrite(RCR_FMU, tmp_path / "evil.fmu", extra={bad: "x"})
    _fails(tmp_path, "unsafe path in the archive", outlet="{type: component, component: r}",
           components="r: {fmu: evil.fmu}")
    assert not (tmp_path.parent / "evil.txt").exists()


def test_a_variable_the_fmu_lacks_lists_the_ones_it_has(tmp_path):
    msg = _fails(tmp_path, "no variable named 'P_portal'",
                 components="liver: {fmu: Cosim.Organs.Liver, inputs: {P_portal: 7 mmHg}}")
    assert "P_pv" in msg and "P_v" in msg


def test_wrong_causality_of_a_port_variable(tmp_path):
    _fails(tmp_path, "'R_ha' has causality 'parameter'",
           outlet="{type: component, component: liver, flow: R_ha, pressure: P_a}")


def test_a_port_needs_one_input_and_one_output(tmp_path):
    _fails(tmp_path, "one input and one output",
           outlet="{type: component, component: liver, flow: Q_a, pressure: P_t_1}")


def test_a_port_variable_of_the_wrong_quantity(tmp_path):
    _fails(tmp_path, "'P_t_1' has unit 'Pa', not a flow",
           outlet="{type: component, component: liver, flow: P_t_1, pressure: P_a}")


def test_a_parameter_with_a_wrong_unit(tmp_path):
    _fails(tmp_path, r"wrong unit for 'R_ha'.*Pa\.s/m3",
           components="liver: {fmu: Cosim.Organs.Liver, parameters: {R_ha: 12 mmHg},"
                      " inputs: {P_pv: 7.5 mmHg, P_v: 3.4 mmHg}}")


def test_a_parameter_that_is_an_input(tmp_path):
    _fails(tmp_path, "'P_pv' has causality 'input'",
           components="liver: {fmu: Cosim.Organs.Liver, parameters: {P_pv: 7 mmHg}}")


def test_a_connection_left_open(tmp_path):
    _fails(tmp_path, "input.*left open: P_v",
           components="liver: {fmu: Cosim.Organs.Liver, inputs: {P_pv: 7.5 mmHg}}")


def test_a_connection_made_twice(tmp_path):
    _fails(tmp_path, "'P_a' is joined to a vessel and also given a value",
           components="liver: {fmu: Cosim.Organs.Liver, inputs: {P_a: 90 mmHg, P_pv: 7.5 mmHg,"
                      " P_v: 3.4 mmHg}}")


def test_a_component_joined_to_no_vessel(tmp_path):
    _fails(tmp_path, "component 'spare' is not joined to any vessel end",
           components=LIVER + "\n  spare: {fmu: Cosim.Terminals.RCR}")


def test_an_unknown_component_at_a_vessel_end(tmp_path):
    _fails(tmp_path, r"unknown component.*'kidney'",
           outlet="{type: component, component: kidney}")


def test_an_input_from_an_unknown_component(tmp_path):
    _fails(tmp_path, "unknown component 'heart'",
           components="liver: {fmu: Cosim.Organs.Liver, inputs: {P_pv: {from: heart.P},"
                      " P_v: 3.4 mmHg}}")


def test_an_implicit_interface_needs_rollback(tmp_path):
    """An FMU that cannot get and set its state is refused for the implicit interface (and
    runs with the lagged one)."""
    pytest.importorskip("pythonfmu")
    fmu = build_pythonfmu("ThirdPartyRCR", tmp_path, state=False)
    s = cca_solver(rcr_port(path=fmu, name="nostate"))
    with pytest.raises(InputError, match="get and set their state.*nostate"):
        s.advance(1)
    s = cca_solver(rcr_port(path=fmu, name="nostate"), interface="lagged")
    s.advance(10)


@pytest.fixture(scope="module")
def failing_fmu(tmp_path_factory):
    pytest.importorskip("pythonfmu")
    return build_pythonfmu("FailingRCR", tmp_path_factory.mktemp("failing"))


def test_an_fmu_that_fails_during_a_step_is_named_with_its_call_time_and_log(failing_fmu):
    s = cca_solver(rcr_port(path=failing_fmu, name="failing", R_p=2.4875e8), dt=1e-4)
    with pytest.raises(ComponentError) as err:
        run(s, probes=[Probe("mid", 0.06)], stop=StopAtTime(0.2), sample_interval=1e-3)
    msg = str(err.value)
    assert "'failing'" in msg and "FailingRCR.fmu" in msg and "doStep" in msg
    assert "returned Discard" in msg and "t = 0.05" in msg
    assert "cannot step past t_fail" in msg                     # the FMU's own log
    assert err.value.partial.series.n >= 50                      # what was computed is kept
    assert err.value.partial.components.n == err.value.partial.series.n


def test_non_real_and_discrete_port_variables_are_refused(failing_fmu, tmp_path):
    shutil.copy(failing_fmu, tmp_path / "FailingRCR.fmu")
    _fails(tmp_path, "'beats' is of type Integer",
           outlet="{type: component, component: f, flow: Q_in, pressure: beats}",
           components="f: {fmu: FailingRCR.fmu}")
    _fails(tmp_path, "'P_sampled' has variability 'discrete'",
           outlet="{type: component, component: f, flow: Q_in, pressure: P_sampled}",
           components="f: {fmu: FailingRCR.fmu}")
