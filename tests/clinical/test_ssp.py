"""SSP 1.0 export of a calibrated liver: the archive validates against the SSP 1.0 schema, and
runs unchanged in the other SSP tools installable here, Ecos (ecospy) and libcosim
(libcosimpy), giving cosim's own FMU stepping to round-off; the rules of OMSimulator's SSP
reader are checked on the archive (OMSimulator has no wheel on PyPI: its sdist downloads its
binaries while it builds, so it cannot be installed here).

The schema files in ``ssp_schema/`` are the SSP standard's own (github.com/modelica/ssp-standard,
tag v1.0.1, BSD 2-Clause, their headers), so validating needs no network.
"""
import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from cosim.cli import main
from cosim.clinical.config import Config
from cosim.clinical.liver import fmu_path, liver_parameters
from cosim.clinical.ssp import INPUTS, SET_NAME, export_liver, identifier, liver_values
from cosim.lumped import parameter_sets
from cosim.fmi.instance import FMUInstance

CHAIN = {"R_ha": 7.2e9, "R_pv": 6.1e7, "R_l": 1.15e7, "P_t": 520.0, "P_a": 12500.0}
OUTPUTS = ("Q_a", "Q_pv", "Q_v", "P_t_1", "P_t_2", "P_t_3")
H, STEPS = 1e-3, 300
SCHEMA = Path(__file__).with_name("ssp_schema")
REPO = Path(__file__).resolve().parents[2]
PHYSIO = REPO / "data" / "cohort" / "physiological_cohort.csv"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


def _values():
    cfg = Config()
    return liver_values(CHAIN, cfg, dict(parameter_sets.get(cfg.liver_set).parameters))


@pytest.fixture
def archive(tmp_path):
    return export_liver(tmp_path / "S1.ssp", _values(), name="S1")


def own_run(values: dict, steps: int = STEPS) -> np.ndarray:
    """cosim's own stepping of the shipped FMU with the archive's values: the outputs after
    each step of ``H``."""
    params = {k: v for k, v in values.items() if k not in INPUTS}
    with FMUInstance(fmu_path(), parameters=params,
                     inputs={k: values[k] for k in INPUTS}) as inst:
        rows = []
        for _ in range(steps):
            inst.step(H)
            rows.append(inst.get(*OUTPUTS))
    return np.array(rows)


def _ecospy():
    try:
        import ecospy
    except (ImportError, OSError) as e:  # OSError: libtbb12 missing
        pytest.fail(f"ecospy cannot be loaded ({e}); install the test extra "
                    "(.venv/bin/pip install -e '.[test]') and Debian's libtbb12 (make setup)")
    return ecospy


def _libcosim():
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
    except (ImportError, OSError) as e:  # OSError: libatomic1 missing (it comes with gcc)
        pytest.fail(f"libcosimpy cannot be loaded ({e}); install the test extra "
                    "(.venv/bin/pip install -e '.[test]') and Debian's gcc (make setup)")
    log_output_level(CosimLogLevel.WARNING)
    return CosimExecution, CosimObserver


def ecos_run(path: Path, steps: int = STEPS, parameter_set: str | None = SET_NAME):
    ecospy = _ecospy()
    sim = ecospy.EcosSimulation(ssp_path=str(path), step_size=H)
    sim.init(parameter_set=parameter_set)
    rows = []
    for _ in range(steps):
        sim.step(1)
        rows.append([sim.get_real(f"liver::{k}") for k in OUTPUTS])
    sim.terminate()
    return np.array(rows)


def libcosim_run(path: Path, steps: int = STEPS):
    """The archive in libcosim with nothing but its path: the step is the one its
    DefaultExperiment annotation gives, the parameter binding is applied by default."""
    CosimExecution, CosimObserver = _libcosim()
    ex = CosimExecution.from_ssp_file(str(path))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    i = ex.slave_index_from_instance_name("liver")
    ref = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
    rows = []
    for _ in range(steps):
        assert ex.step(1)
        rows.append(obs.last_real_values(i, [ref[k] for k in OUTPUTS]))
    assert ex.status().current_time == round(steps * H * 1e9)     # [ns]: the file's step
    return np.array(rows)


# -- the archive -------------------------------------------------------------------------------
def test_archive_layout(archive):
    z = zipfile.ZipFile(archive)
    assert set(z.namelist()) == {"SystemStructure.ssd", "resources/S1.ssv",
                                 "resources/Cosim_Organs_Liver.fmu"}
    ssd = z.read("SystemStructure.ssd").decode()
    assert 'source="resources/S1.ssv"' in ssd and 'version="1.0"' in ssd
    assert z.read("resources/Cosim_Organs_Liver.fmu") == fmu_path().read_bytes()
    ssv = ET.fromstring(z.read("resources/S1.ssv"))
    assert ssv.get("name") == SET_NAME
    values = {p.get("name"): float(p.find("ssv:Real", NS).get("value"))
              for p in ssv.find("ssv:Parameters", NS)}
    assert values == _values()


@pytest.mark.parametrize("member, xsd", [("SystemStructure.ssd", "SystemStructureDescription"),
                                         ("resources/S1.ssv", "SystemStructureParameterValues")])
def test_archive_validates_against_the_ssp_1_0_schema(archive, member, xsd):
    from lxml import etree
    schema = etree.XMLSchema(etree.parse(str(SCHEMA / f"{xsd}.xsd")))
    doc = etree.fromstring(zipfile.ZipFile(archive).read(member))
    assert schema.validate(doc), schema.error_log


def test_the_schema_check_catches_a_wrong_archive(archive):
    from lxml import etree
    schema = etree.XMLSchema(etree.parse(str(SCHEMA / "SystemStructureDescription.xsd")))
    text = zipfile.ZipFile(archive).read("SystemStructure.ssd").decode()
    wrong = text.replace('kind="input"', 'kind="entrance"', 1)
    assert not schema.validate(etree.fromstring(wrong.encode()))


@pytest.mark.parametrize("subject, ident", [("S1", "S1"), ("001", "S_001"),
                                            ("A/1 b", "A_1_b"), ("ß-2", "S__-2")])
def test_names_are_identifiers(subject, ident):
    assert identifier(subject) == ident
    assert re.fullmatch(r"[a-zA-Z][a-zA-Z0-9_-]*", identifier(subject))


def test_omsimulator_reader_rules(tmp_path):
    """What OMSimulator's SSP import (src/OMSimulatorLib: Scope::importModel,
    Model::importFromSnapshot, Model::getSystemType, System::importFromSnapshot,
    SystemWC::importFromSSD_SimulationInformation, ComponentFMUCS::NewComponent; commit
    2940ef11) refuses: a model or system name that is not an identifier; a root child other
    than System, Units, Enumerations, DefaultExperiment; a system without the org.openmodelica
    annotation that gives its type and master (its first ssc:Annotation); a component child
    other than Connectors, ElementGeometry, ParameterBindings; a connector of another kind or
    type than it knows (Connector::NewConnector); a binding whose file is not in the
    archive."""
    p = export_liver(tmp_path / "001.ssp", _values(), name="001")
    z = zipfile.ZipFile(p)
    root = ET.fromstring(z.read("SystemStructure.ssd"))
    ident = re.compile(r"[a-zA-Z][a-zA-Z0-9_-]*")
    assert root.get("version") == "1.0" and ident.fullmatch(root.get("name"))
    tags = [c.tag.split("}")[1] for c in root]
    assert set(tags) <= {"System", "Units", "Enumerations", "DefaultExperiment"}
    system = root.find("ssd:System", NS)
    assert ident.fullmatch(system.get("name"))
    assert {c.tag.split("}")[1] for c in system} <= {
        "Elements", "Connections", "Connectors", "ParameterBindings", "Annotations",
        "ElementGeometry"}
    first = system.find("ssd:Annotations", NS).find("ssc:Annotation", NS)
    assert first.get("type") == "org.openmodelica"
    master = first.find("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    assert master.get("description") == "oms-ma" and float(master.get("stepSize")) > 0
    for comp in system.find("ssd:Elements", NS):
        assert comp.tag == f"{{{NS['ssd']}}}Component" and ident.fullmatch(comp.get("name"))
        assert comp.get("type") == "application/x-fmu-sharedlibrary"
        assert {c.tag.split("}")[1] for c in comp} <= {"Connectors", "ElementGeometry",
                                                       "ParameterBindings"}
        for c in comp.find("ssd:Connectors", NS):     # Connector::NewConnector
            assert c.get("kind") in ("input", "output", "parameter", "calculatedParameter")
            assert c.find("ssc:Real", NS) is not None and ident.fullmatch(c.get("name"))
        for b in comp.find("ssd:ParameterBindings", NS):
            assert b.get("source") in z.namelist() and b.get("source").endswith(".ssv")
        md = zipfile.ZipFile(z.open(comp.get("source"))).read("modelDescription.xml")
        fmu = ET.fromstring(md)
        assert fmu.get("fmiVersion") == "2.0" and fmu.find("CoSimulation") is not None
    # the step the three tools are given is one
    exp = root.find("ssd:DefaultExperiment", NS)
    osp = exp.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert float(osp.get("baseStepSize")) == float(master.get("stepSize")) == H


# -- the archive in the other tools -------------------------------------------------------------
def test_ecos_runs_the_archive_like_cosim(archive):
    ecos = ecos_run(archive)
    own = own_run(_values())
    np.testing.assert_allclose(ecos, own, rtol=1e-12, atol=0)
    # the subject's resistances were applied (the FMU's defaults give another flow)
    assert ecos[-1, 0] == pytest.approx((CHAIN["P_a"] - ecos[-1, 3]) / CHAIN["R_ha"], rel=1e-9)


def test_ecos_applies_the_set_only_when_it_is_named(archive):
    """What docs/clinical.md says of Ecos: its SSP reader makes the binding a named set, and
    ``init()`` without the name runs the FMU's own defaults (a change of Ecos fails here)."""
    unnamed = ecos_run(archive, 20, parameter_set=None)
    assert not np.allclose(unnamed, own_run(_values(), 20), rtol=1e-3)


def test_libcosim_runs_the_archive_like_cosim(archive):
    theirs = libcosim_run(archive)
    np.testing.assert_allclose(theirs, own_run(_values()), rtol=1e-12, atol=0)
    assert theirs[-1, 0] == pytest.approx((CHAIN["P_a"] - theirs[-1, 3]) / CHAIN["R_ha"],
                                          rel=1e-9)


def test_a_subject_id_that_is_no_identifier_runs_too(tmp_path):
    p = export_liver(tmp_path / "001.ssp", _values(), name="001/x")
    np.testing.assert_allclose(libcosim_run(p, 20), own_run(_values(), 20), rtol=1e-12, atol=0)
    np.testing.assert_allclose(ecos_run(p, 20), own_run(_values(), 20), rtol=1e-12, atol=0)


# -- cosim calibrate --ssp with the physiological chain (the default) --------------------------
def test_ssp_export_of_the_physiological_chain(tmp_path, capsys):
    import json
    out = tmp_path / "out"
    code = main(["calibrate", str(PHYSIO), "--out", str(out), "--subjects", "PHY04",
                 "--workers", "1", "--ssp", "PHY04"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "wrote 1 SSP archive(s)" in err
    p = out / "ssp" / "PHY04.ssp"
    rec = json.loads((out / "subjects" / "PHY04.json").read_text())
    setting = rec["liver"]["fmu"]["setting"]
    ssv = ET.fromstring(zipfile.ZipFile(p).read("resources/PHY04.ssv"))
    values = {q.get("name"): float(q.find("ssv:Real", NS).get("value"))
              for q in ssv.find("ssv:Parameters", NS)}
    for k in ("R_ha", "R_pv", "R_l", "P_a", "P_pv", "P_v"):
        assert values[k] == setting[k], k
    assert values["P_t_1_0"] == values["P_t_3_0"] == setting["P_t"]
    # the subject's liver, as the chain calibrated it: in libcosim it gives cosim's own run, and
    # at its setting's mean pressures the hepatic-artery flow the chain's FMU check found
    theirs = libcosim_run(p)
    np.testing.assert_allclose(theirs, own_run(values), rtol=1e-12, atol=0)
    params = liver_parameters(setting["R_ha"], setting["R_pv"], setting["R_l"], setting["P_t"],
                              Config().liver_set)
    assert all(values[k] == v for k, v in params.items())
    Q_a_mean = (setting["P_a"] - setting["P_t"]) / setting["R_ha"]
    assert Q_a_mean == pytest.approx(rec["liver"]["fmu"]["Q_a"], rel=0.05)
    assert theirs[-1, 0] == pytest.approx(Q_a_mean, rel=0.01)


def test_a_setting_without_every_key_is_one_message_naming_the_record():
    from cosim.clinical.ssp import SETTING, values_from_setting
    from cosim.core.errors import InputError
    setting = {k: 1.0 for k in SETTING if k != "R_pv"}
    with pytest.raises(InputError) as err:
        values_from_setting(setting, {}, source="out/subjects/S1.json")
    msg = str(err.value)
    assert msg.startswith("out/subjects/S1.json: liver.fmu.setting: the liver's setting lacks R_pv")
    assert "allowed: a setting with the keys" in msg
