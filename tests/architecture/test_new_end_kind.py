"""The worked example of docs/architecture.md, for real: a new native end condition (a
constant impedance, ``p = P_out + Z q``) defined by one record (the docs' python block, run
here as a module of its own) is picked up by the scenario schema, the scenario's builder, the
warm start and the docs table, and nothing else needs to know of it. (Its compiled solve, the third file, would be a branch
in cosim/numerics/ends.py; the kernel is not run here.)"""

import importlib.util
import math
import re
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from cosim.core.errors import InputError
from cosim.io import schema
from cosim.io.scenario import EndBuilder
from cosim.model import end_kinds
from cosim.model.boundary_conditions import Flow, Resistance
from cosim.model.vessel import Vessel
from cosim.numerics import codes
from cosim.physics.blood import Blood
from cosim.solve.initial_state import apply_mean_flow_state
from cosim.solve.solver import VesselSolver

REPO = Path(__file__).resolve().parents[2]


def _documented_record() -> str:
    """The python block of docs/architecture.md's worked example (the record)."""
    text = (REPO / "docs" / "architecture.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    found = [b for b in blocks if "IMPEDANCE = EndKind(" in b]
    assert len(found) == 1, "docs/architecture.md: the worked example's record is gone"
    return found[0]


MMHG = 133.322387415


@pytest.fixture
def impedance(tmp_path):
    path = tmp_path / "impedance_end.py"
    path.write_text(_documented_record())
    spec = importlib.util.spec_from_file_location("impedance_end", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    with end_kinds.registered(mod.IMPEDANCE) as rec:
        yield rec
    assert end_kinds.by_name("impedance") is None and end_kinds.by_code(13) is None


def _scenario(outlet):
    return {"name": "t", "run": {"t_end": 0.1},
            "vessels": [{"name": "v", "length": "10 cm", "dx": "2 mm", "radius": "3 mm",
                         "beta": 3e7}],
            "inlet": {"type": "flow", "flow": "5 ml/s"}, "outlet": outlet}


def test_a_new_record_makes_its_schema_builder_warm_start_and_docs_row(impedance):
    Spec = schema.scenario_spec(schema.end_specs())
    spec = Spec.model_validate(_scenario({"type": "impedance", "Z": "1 mmHg*s/ml",
                                          "P_out": "5 mmHg"}))
    Z, P_out = spec.outlet.Z, spec.outlet.P_out
    assert Z == pytest.approx(MMHG * 1e6) and P_out == pytest.approx(5 * MMHG)
    with pytest.raises(ValidationError, match="extra"):
        Spec.model_validate(_scenario({"type": "impedance", "Z": 1e8, "R": 1}))
    with pytest.raises(ValidationError, match="Z"):
        Spec.model_validate(_scenario({"type": "impedance"}))
    # the file schema of cosim (made at import, before the record) does not know it
    with pytest.raises(ValidationError):
        schema.ScenarioSpec.model_validate(_scenario({"type": "impedance", "Z": 1e8}))

    cond = EndBuilder(impedance).build(None, spec.outlet, "outlet")
    assert cond.kind == 13 and end_kinds.by_code(cond.kind) is impedance
    par = cond.parameters()
    assert par[codes.PAR_R] == Z and par[codes.PAR_POUT] == P_out
    with pytest.raises(InputError, match="impedance Z must be > 0"):
        impedance.make(Z=-1.0)

    # the warm start takes its rule: the same state as a resistance Z to P_out, bit for bit
    vessel = Vessel.artery("v", 0.1, 2e-3, math.pi * 3e-3**2, 3e7)
    blood = Blood()
    s_new = VesselSolver(vessel, blood, Flow(5e-6), cond)
    s_ref = VesselSolver(vessel, blood, Flow(5e-6), Resistance(Z, P_out))
    assert apply_mean_flow_state(s_new) and apply_mean_flow_state(s_ref)
    np.testing.assert_array_equal(s_new.A, s_ref.A)
    np.testing.assert_array_equal(s_new.Q, s_ref.Q)
    assert np.all(s_new.Q > 0)

    assert ("| `impedance` | `Z` [Pa s/m^3], `P_out` [Pa] = 0 | constant impedance: "
            "`p = P_out + Z Q` |") in end_kinds.docs_table()


def test_a_record_cannot_take_a_name_or_code_already_taken():
    taken = end_kinds.EndKind("flow", (99,), (), None, lambda c, s, p: None, "x")
    with pytest.raises(ValueError, match="already taken"):
        with end_kinds.registered(taken):
            pass
    clash = end_kinds.EndKind("other", (codes.END_RCR,), (), None, lambda c, s, p: None, "x")
    with pytest.raises(ValueError, match="already taken"):
        with end_kinds.registered(clash):
            pass


def test_every_kernel_code_of_an_end_has_one_record():
    end_codes = [v for k, v in vars(codes).items() if k.startswith("END_") and k != "END_JUNCTION"
                 and isinstance(v, int)]
    owners = [[r.name for r in end_kinds.RECORDS if c in r.codes] for c in end_codes]
    assert all(len(o) == 1 for o in owners), dict(zip(end_codes, owners))


def test_the_schema_classes_and_conditions_are_the_records():
    """Each scenario kind's schema class has ``type`` and the record's keys, in order, required
    as the record says; a record's condition takes its keys by name."""
    import inspect
    for rec in end_kinds.scenario_kinds():
        fields = schema.END_SPECS[rec.name].model_fields
        assert list(fields) == ["type"] + [k.name for k in rec.keys], rec.name
        assert [fields[k.name].is_required() for k in rec.keys] == [k.required for k in rec.keys]
        if rec.condition is not None and not any(k.kind == "waveform" for k in rec.keys):
            names = set(inspect.signature(rec.condition).parameters)
            assert {k.name for k in rec.keys} <= names, rec.name
