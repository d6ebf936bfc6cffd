"""The solver owns its coupling to the 0-D components (``solver.coupling``), and its packed
arrays are the fields of its bundles read by name: no module writes a solver's private
attributes, and a field added to a bundle shifts no name."""

import re
from pathlib import Path

import pytest

from cosim.io import loader
from cosim.numerics.bundles import Layout, Work
from cosim.solve.coupling import Coupling

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def solver():
    scen = loader.load(REPO / "scenarios" / "single_artery_cca.yaml")
    return scen.solver(terminals="fmu", threads=1)


def test_the_bundle_fields_are_read_by_name(solver):
    for name in Layout._fields:
        if name != "rho":
            assert getattr(solver, name) is getattr(solver.layout, name), name
    for name in ("endA", "endU", "vol", "diag"):
        assert getattr(solver, name) is getattr(solver.work, name), name
    assert set(("dA", "dQ")) <= set(Work._fields)
    with pytest.raises(AttributeError, match="solver.off is solver.layout.off"):
        solver.off = solver.off.copy()


def test_the_solver_owns_its_coupling(solver):
    c = solver.coupling
    assert isinstance(c, Coupling) and c.solver is solver
    assert solver.components is c.components and len(c.components) == 1
    assert not solver.components_started
    assert solver.start_components() and c.started and solver.components_started
    assert solver.ports is c.ports and c.ports.end_comp[1] == 0     # the outlet's RCR FMU
    assert solver.component_variables == c.variable_names
    assert c.variable_names and all(n.startswith("terminal out.") for n in c.variable_names)
    assert c.counters()["terminal out"]["steps"] == 0


def test_no_module_writes_a_solvers_private_attributes():
    write = re.compile(r"\b(solver|s|self\.s|self\.solver)\._[a-z]\w*\s*(\[[^\]]*\])?\s*=[^=]")
    found = [f"{p.relative_to(REPO)}:{k}: {line.strip()}"
             for p in sorted((REPO / "cosim").rglob("*.py"))
             for k, line in enumerate(p.read_text().splitlines(), start=1)
             if write.search(line)]
    assert not found, found
