"""Inputs that are not Real take constants of their type (Integer, Boolean, String;
Enumeration and FMI 3.0's Int8...UInt64 the same way), checked before the run; FMI 3.0 array
variables are refused when the FMU is read."""

import re
import shutil
import zipfile

import numpy as np
import pytest

from cosim.core.errors import InputError
from cosim.io import loader
from cosim.model.components import Component, FMUComponent, Port
from cosim.model.components.library import model_fmu

from coupling_helpers import REPO, RCR_CCA, build_pythonfmu, cca_solver, native_rcr

pytest.importorskip("pythonfmu")


@pytest.fixture(scope="module")
def typed_fmu(tmp_path_factory):
    return build_pythonfmu("TypedRCR", tmp_path_factory.mktemp("typed"))


def _typed_port(path, **inputs):
    fmu = FMUComponent(path, "typed", RCR_CCA)
    return Port(Component(fmu, inputs), flow="Q_in", pressure="P_in")


@pytest.mark.parametrize("interface", ["implicit", "lagged"])
def test_integer_boolean_and_string_inputs_reach_the_fmu(typed_fmu, interface):
    """n_parallel = 2 halves R_p: the run is the native RCR's with R_p / 2 (to round-off in the
    implicit exchange); bypass = true is R_p = 0."""
    for inputs, r_p in (({"n_parallel": 2, "bypass": False, "mode": "windkessel"},
                         RCR_CCA["R_p"] / 2),
                        ({"n_parallel": 1, "bypass": True, "mode": "windkessel"}, 0.0)):
        native = cca_solver(native_rcr().__class__(**{**RCR_CCA, "R_p": r_p}), dt=1e-4,
                            dx=4e-3)
        typed = cca_solver(_typed_port(typed_fmu, **inputs), dt=1e-4, dx=4e-3,
                           interface=interface)
        native.advance(1500)
        typed.advance(1500)
        err = np.max(np.abs(typed.Q - native.Q)) / np.max(np.abs(native.Q))
        assert err < (1e-9 if interface == "implicit" else 2e-3), (inputs, err)


SCENARIO = """
name: carotid into an RCR with typed inputs
blood: {rho: 1060 kg/m^3, mu: 4 mPa*s}
vessels:
  - {name: cca, length: 126 mm, radius: 2.6485 mm, E: 700 kPa, h0: 0.24 mm, dx: 4 mm}
inlet: {type: flow, flow: {table: cca_inlet.dat, unit: m^3/s}}
outlet: {type: component, component: rcr, flow: Q_in, pressure: P_in}
components:
  rcr:
    fmu: TypedRCR.fmu
    parameters: {R_p: 2.4875e8, R_d: 1.8697e9, C: 1.7529e-10}
    inputs: INPUTS
run: {initial_state: rest, t_end: 0.05 s, sample_interval: 1 ms}
"""


def _scenario(tmp_path, typed_fmu, inputs):
    shutil.copy(typed_fmu, tmp_path / "TypedRCR.fmu")
    shutil.copy(REPO / "scenarios" / "data" / "cca_inlet.dat", tmp_path / "cca_inlet.dat")
    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO.replace("INPUTS", inputs))
    return loader.load(path)


def test_a_scenario_sets_typed_inputs(typed_fmu, tmp_path):
    sc = _scenario(tmp_path, typed_fmu, "{n_parallel: 2, bypass: false, mode: windkessel}")
    s = sc.solver()
    s.advance(100)
    raw = s.components[0].fmu.instance.raw
    v = s.components[0].fmu.variables
    assert raw.getInteger([v["n_parallel"].vr]) == [2]
    assert raw.getBoolean([v["bypass"].vr]) == [False]
    assert raw.getString([v["mode"].vr]) == [b"windkessel"] or \
        raw.getString([v["mode"].vr]) == ["windkessel"]


@pytest.mark.parametrize("inputs, message", [
    ("{bypass: false, mode: windkessel}", r"input\(s\) left open: n_parallel"),
    ("{n_parallel: 2.5, bypass: false, mode: windkessel}",
     r"'n_parallel' is of type Integer \(got 2.5\); allowed: an integer \(Integer\)"),
    ("{n_parallel: true, bypass: false, mode: windkessel}",
     r"'n_parallel' is of type Integer.*allowed: an integer"),
    ("{n_parallel: 3000000000, bypass: false, mode: windkessel}",
     r"value out of range for 'n_parallel' \(Integer\).*-2147483648 .. 2147483647"),
    ("{n_parallel: 2, bypass: 1, mode: windkessel}",
     r"'bypass' is of type Boolean.*allowed: true or false"),
    ("{n_parallel: 2, bypass: false, mode: 3}", r"'mode' is of type String.*allowed: a text"),
    ("{n_parallel: {from: rcr.P_in}, bypass: false, mode: windkessel}",
     r"input 'n_parallel' is of type Integer; it takes a constant only"),
])
def test_typed_inputs_are_checked(typed_fmu, tmp_path, inputs, message):
    with pytest.raises(InputError, match=message) as err:
        _scenario(tmp_path, typed_fmu, inputs)
    assert "components.rcr.inputs" in str(err.value)
    assert str(tmp_path / "s.yaml") in str(err.value)


def _edited_fmu(tmp_path, fmi, edit):
    """cosim's RCR FMU with its modelDescription.xml edited by ``edit`` (text -> text)."""
    src = model_fmu("Cosim.Terminals.RCR", fmi)
    out = tmp_path / f"edited{fmi[0]}.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(out, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
    return out


def test_array_inputs_and_outputs_are_refused_at_load(tmp_path):
    """An FMI 3.0 output with <Dimension>: refused when the FMU is read, naming it (before,
    it passed the load check and failed when cosim read it as a scalar)."""
    def add_array(xml):
        var = ('<Float64 name="P_branches" valueReference="900" causality="output" '
               'variability="continuous"><Dimension start="3"/></Float64>')
        xml = xml.replace("</ModelVariables>", var + "</ModelVariables>")
        return re.sub(r"(<Outputs>)", r'\1<Unknown valueReference="900"/>', xml)
    path = _edited_fmu(tmp_path, "3.0", add_array)
    with pytest.raises(InputError, match=r"array inputs or outputs \(FMI 3.0 <Dimension>\) "
                                         r"are not supported: P_branches.*allowed: an FMU "
                                         r"whose inputs and outputs are scalars"):
        FMUComponent(path, "arr")


def test_an_enumeration_input_takes_an_item_name_or_value(tmp_path):
    def add_enum(xml):
        types = ('<TypeDefinitions><SimpleType name="Bed"><Enumeration>'
                 '<Item name="systemic" value="1"/><Item name="pulmonary" value="2"/>'
                 '</Enumeration></SimpleType></TypeDefinitions>')
        xml = xml.replace("</UnitDefinitions>", "</UnitDefinitions>" + types, 1)
        var = ('<ScalarVariable name="bed" valueReference="900" causality="input" '
               'variability="discrete"><Enumeration declaredType="Bed" start="1"/>'
               '</ScalarVariable>')
        return xml.replace("</ModelVariables>", var + "</ModelVariables>")
    fmu = FMUComponent(_edited_fmu(tmp_path, "2.0", add_enum), "enum")
    v = fmu.variables["bed"]
    assert fmu.typed_constant(v, "pulmonary", "k") == 2
    assert fmu.typed_constant(v, 1, "k") == 1
    with pytest.raises(InputError, match=r"3 is not an item of the enumeration of 'bed'.*"
                                         r"systemic \(1\), pulmonary \(2\)"):
        fmu.typed_constant(v, 3, "k")
    with pytest.raises(InputError, match=r"'bed' is of type Enumeration.*one of systemic"):
        fmu.typed_constant(v, "renal", "k")
