"""One record per cosim organ model (cosim.model.components.records): every built FMU has
one, and every record holds against its FMU (port variables with the record's causality and SI
units, the terminal twin's parameters, the thresholds' variables), its Modelica source and
the docs."""

from pathlib import Path

import pytest

from cosim.core import resources
from cosim.fmi.fmu import FMUComponent, dimension_of
from cosim.model import boundary_conditions as bc
from cosim.model.components import library, records

REPO = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_every_built_fmu_has_a_record_and_every_record_an_fmu(fmi):
    built = {p.name for p in (resources.fmus() / f"fmi{fmi[0]}").glob("*.fmu")}
    assert built == {m.fmu_name for m in records.MODELS}


@pytest.mark.parametrize("model", records.MODELS, ids=lambda m: m.name)
def test_a_record_holds_against_its_fmu_source_and_docs(model):
    assert (resources.modelica() / model.source).is_file()
    listing = model.source.split("/", 1)[1]              # Terminals/RCR.mo
    assert listing in (REPO / "docs" / "organ-models.md").read_text()
    fmu = FMUComponent(library.model_fmu(model.name), "c")
    if model.port is not None:
        for var, role in ((model.port.flow, "flow"), (model.port.pressure, "pressure")):
            v = fmu.variables[var]
            assert v.causality == model.port.causality(var), var
            assert v.dimension == dimension_of(records.PortSpec.UNITS[role]), var
        assert library.default_ports(model.name) == (model.port.flow, model.port.pressure)
    else:
        assert library.default_ports(model.name) is None
        assert model.steady is None              # a steady state needs a port
    if model.twin_of is not None:
        assert model.port is not None and model.port.takes == "flow"
        params = {v.name for v in fmu.variables.values() if v.causality == "parameter"}
        sample = {bc.RCR: bc.RCR(1e8, 1e9, 1e-10), bc.Resistance: bc.Resistance(1e9)}
        assert set(model.twin_parameters(sample[model.twin_of])) <= params
    for th in model.thresholds:
        assert th.variable in fmu.variables and th.meaning and th.source


def test_the_twins_and_thresholds_are_the_records():
    assert records.twin_of(bc.RCR(1e8, 1e9, 1e-10)).name == "Cosim.Terminals.RCR"
    assert records.twin_of(bc.Resistance(1e9)).name == "Cosim.Terminals.Resistance"
    assert records.twin_of(bc.Flow(1.0)) is None
    assert library.THRESHOLDS == {m.name: m.thresholds for m in records.MODELS if m.thresholds}
