"""Verification 1: fmpy's validator finds no problem in any FMU; the FMUs carry what the
issue asks for (interfaces, capabilities, units, descriptions, sources, binary)."""
from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from cosim.lumped.build import MODELS

VERSIONS = ("2.0", "3.0")


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_validate_fmu_reports_no_problem(fmu_path, model, version):
    assert validate_fmu(str(fmu_path(model, version))) == []


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_capabilities_units_descriptions(fmu_path, model, version):
    md = read_model_description(str(fmu_path(model, version)))
    assert md.fmiVersion == version
    assert md.coSimulation is not None and md.modelExchange is not None
    root = ET.fromstring(zipfile.ZipFile(fmu_path(model, version)).read("modelDescription.xml"))
    suffix = "" if version == "2.0" else "s"
    state = "FMUstate" if version == "2.0" else "FMUState"
    for kind in ("CoSimulation", "ModelExchange"):
        caps = root.find(kind).attrib
        assert caps[f"canGetAndSet{state}"] == "true"
        assert caps[f"canSerialize{state}"] == "true"
        assert caps[f"providesDirectionalDerivative{suffix}"] == "true"
    assert root.find("CoSimulation").attrib["canHandleVariableCommunicationStepSize"] == "true"
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        if v.causality == "independent":
            continue
        assert v.description, f"{v.name} has no description"
        assert v.unit in units, f"{v.name} has no declared unit"


@pytest.mark.parametrize("version", VERSIONS)
def test_source_fmu_and_binary(fmu_path, version):
    path = fmu_path("Cosim.Organs.Liver", version)
    names = set(zipfile.ZipFile(path).namelist())
    platform = "linux64" if version == "2.0" else "x86_64-linux"
    assert f"binaries/{platform}/Cosim_Organs_Liver.so" in names
    for f in ("cm_model.c", "cm_model_data.c", "cosim_core.c", "cosim_core.h"):
        assert f"sources/{f}" in names
    if version == "3.0":
        assert "sources/buildDescription.xml" in names
        assert "sources/fmi3_api.c" in names
    else:
        root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
        listed = {f.attrib["name"] for f in root.find("CoSimulation/SourceFiles")}
        assert listed == {"cm_model.c", "cm_model_data.c", "cosim_core.c", "fmi2_api.c"}


def test_liver_units_are_si(fmu_path):
    md = read_model_description(str(fmu_path("Cosim.Organs.Liver", "2.0")))
    unit = {v.name: v.unit for v in md.modelVariables}
    assert unit["R_ha"] == "Pa.s/m3"
    assert unit["C_l"] == "m3/(Pa.kg)"
    assert unit["M_1"] == "kg"
    assert unit["P_a"] == "Pa"
    assert unit["Q_v"] == "m3/s"
    assert unit["der(P_t_1)"] == "Pa/s"
    base = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert (base["Pa"].kg, base["Pa"].m, base["Pa"].s) == (1, -1, -2)
