"""Twin experiment: measurements made by the forward model from known parameters, with the
noise of cosim.clinical.twin.NOISE, estimated back.

Stated tolerances (cosim.clinical.twin.TOLERANCE): the identifiable estimator recovers beta
within 15 %; R_tot and the liver resistances lie within 3 propagated standard deviations.
The paper's mean-flow criterion, confined to its range 1e6-1e7 Pa/m, misses a beta of
1e8 Pa/m by far (it cannot see beta, reading notes item 17)."""
import pytest

from cosim.clinical import twin
from cosim.clinical.config import Config


@pytest.fixture(scope="module")
def result(bundled):
    case = twin.make_case("twin-test", bundled.subjects[1], beta=1.0e8, seed=7)
    return twin.run_twin_case(case, Config())


def test_identifiable_estimator_recovers_beta(result):
    d = result["recovery"]["beta"]
    assert abs(d["error_identifiable"]) <= 0.15
    assert d["identifiable_sd"] > 0


@pytest.mark.parametrize("q", ["R_tot", "R_ha", "R_pv", "R_l"])
def test_resistances_within_three_sd(result, q):
    d = result["recovery"][q]
    assert d["within_tolerance"], d


def test_paper_criterion_does_not_recover_beta(result):
    d = result["recovery"]["beta"]
    assert d["paper"] is None or abs(d["error_paper"]) > 3 * abs(d["error_identifiable"])
