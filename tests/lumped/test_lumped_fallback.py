"""The Python fallback (cosim.lumped.fallback) and the rumoca -> Base Modelica -> CasADi
translation of modelica/ give the same models: same variables and metadata, and the same
equations, Jacobians, start values and checks at random points."""
from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest

from cosim.lumped.build import default_modelica_root
from cosim.lumped.fallback import FALLBACKS
from cosim.lumped.translate import translate


@pytest.fixture(scope="module")
def translated():
    return {c: translate(default_modelica_root(), c) for c in FALLBACKS}


@pytest.mark.parametrize("class_name", sorted(FALLBACKS))
def test_same_variables_and_metadata(translated, class_name):
    a, b = translated[class_name], FALLBACKS[class_name]()
    assert (a.route, b.route) == ("rumoca+casadi", "casadi-fallback")
    assert a.class_name == b.class_name and a.description == b.description
    for kind in ("parameters", "inputs", "states", "outputs"):
        assert [asdict(v) for v in getattr(a, kind)] == [asdict(v) for v in getattr(b, kind)], kind
    assert a.state_outputs == b.state_outputs
    assert [c.message for c in a.check_info] == [c.message for c in b.check_info]


def _random_point(model, rng, valid=True):
    p = model.default_parameters() * rng.uniform(0.5, 2.0, len(model.parameters))
    if not valid:
        p = p * rng.choice([-1.0, 0.0, 1.0], len(p))
    x = rng.uniform(-2000.0, 20000.0, len(model.states))
    u = np.array([(v.start or 1.0) * rng.uniform(-2.0, 3.0) + rng.uniform(-1, 1) * 1e-6
                  for v in model.inputs])
    return x, u, p


@pytest.mark.parametrize("class_name", sorted(FALLBACKS))
def test_same_equations(translated, class_name):
    a, b = translated[class_name], FALLBACKS[class_name]()
    fa, fb = a.functions(), b.functions()
    rng = np.random.default_rng(20261213)
    for trial in range(50):
        x, u, p = _random_point(a, rng, valid=trial % 5 != 0)
        for name in ("cm_ode", "cm_out", "cm_jac"):
            ra, rb = fa[name](x, u, p), fb[name](x, u, p)
            ra, rb = (ra,) if not isinstance(ra, tuple) else ra, (rb,) if not isinstance(rb, tuple) else rb
            for ea, eb in zip(ra, rb):
                np.testing.assert_allclose(np.array(ea), np.array(eb), rtol=1e-13, atol=0,
                                           err_msg=f"{class_name} {name}")
        for name in ("cm_x0", "cm_chk"):
            np.testing.assert_array_equal(np.array(fa[name](p)), np.array(fb[name](p)))


def test_checks_detect_what_they_should(translated):
    liver = translated["Cosim.Organs.Liver"].functions()["cm_chk"]
    names = [v.name for v in translated["Cosim.Organs.Liver"].parameters]
    p = translated["Cosim.Organs.Liver"].default_parameters()
    assert np.all(np.array(liver(p)) == 1.0)
    bad = p.copy()
    bad[names.index("M_1")] += 0.01
    assert np.array(liver(bad)).ravel().tolist() == [1, 1, 1, 1, 1, 0]
