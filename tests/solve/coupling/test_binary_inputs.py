"""FMI 3.0 Binary inputs of a third-party FMU take constants (bytes, or their hex digits as FMI
writes a Binary start value), checked before the run and set at initialization.

The FMU is the Reference FMUs' Feedthrough (Modelica Association, BSD 2-Clause:
``reference_fmus/LICENSE.txt``; the sources of github.com/modelica/Reference-FMUs at commit
1258711a, the files it needs for FMI 3.0 co-simulation), built here with gcc: its
``Binary_output`` is its ``Binary_input``.
"""
import re
import shutil
import subprocess
import zipfile

import pytest

from cosim.core.errors import InputError
from cosim.io import loader
from cosim.model.components import Component, FMUComponent
from cosim.model.components.component import Setting

from coupling_helpers import REPO

SOURCES = REPO / "tests" / "solve" / "coupling" / "reference_fmus"
# constants for the Feedthrough's other inputs (all must be given to place it)
OTHERS = {"Float32_continuous_input": 0.0, "Float32_discrete_input": 0.0,
          "Float64_discrete_input": 0.0, "Int8_input": 1, "UInt8_input": 1, "Int16_input": 1,
          "UInt16_input": 1, "Int32_input": 1, "UInt32_input": 1, "Int64_input": 1,
          "UInt64_input": 1, "Boolean_input": False, "String_input": "s",
          "Enumeration_input": 1}


def _build(out, edit=None):
    """The Feedthrough FMU (FMI 3.0) from its sources; ``edit``: text -> text of its
    modelDescription.xml."""
    from fmpy import platform_tuple
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc is needed to build the Reference FMU Feedthrough: make setup (Debian's "
                    "gcc)")
    lib = out / "Feedthrough.so"
    subprocess.run([gcc, "-shared", "-fPIC", "-O1", "-DFMI_VERSION=3", "-DDISABLE_PREFIX",
                    f"-I{SOURCES / 'include'}", f"-I{SOURCES / 'Feedthrough'}",
                    str(SOURCES / "src" / "fmi3Functions.c"),
                    str(SOURCES / "src" / "cosimulation.c"),
                    str(SOURCES / "Feedthrough" / "model.c"), "-o", str(lib), "-lm"],
                   check=True, capture_output=True)
    xml = (SOURCES / "Feedthrough" / "FMI3.xml").read_text()
    fmu = out / "Feedthrough.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", edit(xml) if edit else xml)
        z.write(lib, f"binaries/{platform_tuple}/Feedthrough.so")
    return fmu


@pytest.fixture(scope="module")
def feedthrough(tmp_path_factory):
    return _build(tmp_path_factory.mktemp("feedthrough"))


def _started(path, binary):
    """The FMU placed with ``Binary_input = binary``, initialized as the master does it."""
    comp = Component(FMUComponent(path, "ft"), {**OTHERS, "Binary_input": binary,
                                                "Float64_continuous_input": 1.0})
    inputs = {k: (v.value if isinstance(v, Setting) else v) for k, v in comp.inputs.items()}
    comp.fmu.start(0.0, inputs)
    return comp


@pytest.mark.parametrize("given, data", [("00ff10", b"\x00\xff\x10"),
                                         ("0x666F6F", b"foo"),
                                         (b"\x00bin\x00", b"\x00bin\x00"),
                                         ("", b"")])
def test_a_binary_input_reaches_the_fmu(feedthrough, given, data):
    comp = _started(feedthrough, given)
    assert comp.inputs["Binary_input"] == Setting(data)
    raw, v = comp.fmu.instance.raw, comp.fmu.variables
    assert raw.getBinary([v["Binary_input"].vr]) == [data]
    comp.fmu.instance.step(1e-3)
    assert raw.getBinary([v["Binary_output"].vr]) == [data]      # Feedthrough: out = in
    assert raw.getFloat64([v["Float64_continuous_output"].vr]) == [1.0]


def test_the_binary_start_value_is_read_as_bytes(feedthrough):
    assert FMUComponent(feedthrough, "ft").variables["Binary_input"].start == b"foo"


@pytest.mark.parametrize("value, message", [
    ("zz", r"'Binary_input' is of type Binary and this is not hex digits.*allowed: bytes as "
           r"hex digits, two per byte"),
    ("abc", r"not hex digits"),
    (12, r"'Binary_input' is of type Binary \(got 12\).*allowed: bytes as hex digits"),
    (True, r"'Binary_input' is of type Binary"),
])
def test_binary_constants_are_checked(feedthrough, value, message):
    with pytest.raises(InputError, match=message):
        Component(FMUComponent(feedthrough, "ft"), {"Binary_input": value})


def test_a_binary_longer_than_its_max_size_is_refused(tmp_path):
    path = _build(tmp_path, lambda xml: xml.replace(
        '<Binary name="Binary_input" valueReference="31" causality="input"',
        '<Binary name="Binary_input" valueReference="31" causality="input" maxSize="2"'))
    with pytest.raises(InputError, match=r"3 bytes is more than 'Binary_input' takes "
                                         r"\(maxSize 2\).*allowed: at most 2 bytes"):
        Component(FMUComponent(path, "ft"), {"Binary_input": "010203"})
    Component(FMUComponent(path, "ft"), {"Binary_input": "0102"})


SCENARIO = """
name: carotid into the Feedthrough
blood: {rho: 1060 kg/m^3, mu: 4 mPa*s}
vessels:
  - {name: cca, length: 126 mm, radius: 2.6485 mm, E: 700 kPa, h0: 0.24 mm, dx: 4 mm}
inlet: {type: flow, flow: {table: cca_inlet.dat, unit: m^3/s}}
outlet: {type: component, component: ft, flow: Float64_continuous_output,
         pressure: Float64_continuous_input}
components:
  ft:
    fmu: Feedthrough.fmu
    fmi: "3.0"
    inputs: INPUTS
run: {initial_state: rest, t_end: 0.01 s, sample_interval: 1 ms}
"""


def _scenario(tmp_path, feedthrough, binary):
    shutil.copy(feedthrough, tmp_path / "Feedthrough.fmu")
    shutil.copy(REPO / "scenarios" / "data" / "cca_inlet.dat", tmp_path / "cca_inlet.dat")
    others = ", ".join(f"{k}: {v!r}".replace("False", "false") for k, v in OTHERS.items())
    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO.replace("INPUTS", "{" + others + f", Binary_input: {binary}}}"))
    return path


def test_a_scenario_takes_a_binary_input_as_quoted_hex(tmp_path, feedthrough):
    sc = loader.load(_scenario(tmp_path, feedthrough, "'0a0b'"))
    assert sc.components["ft"].inputs["Binary_input"] == Setting(b"\n\x0b")


def test_a_scenario_with_unquoted_digits_is_told_to_quote_them(tmp_path, feedthrough):
    path = _scenario(tmp_path, feedthrough, "1234")
    with pytest.raises(InputError, match=re.escape("quoted in a scenario file")) as err:
        loader.load(path)
    assert "components.ft.inputs.Binary_input" in str(err.value) and str(path) in str(err.value)
