"""The fit's covariance (sandwich of the square system), the stiffness weights, and the twin
experiment's bookkeeping, checked against brute force on a linear model."""
import math

import numpy as np

from cosim.clinical.physiological import identifiability as idf
from cosim.clinical.physiological import twin

COLUMNS = list(idf.CANDIDATES) + [f"D:{s}" for s in idf.GEOMETRY_SITES]


def _linear_model(rng):
    J = rng.normal(size=(len(idf.CONDITIONS), len(COLUMNS)))
    for f, c in idf.CONDITION.items():            # each condition sees its parameter well
        J[idf.CONDITIONS.index(c), COLUMNS.index(f)] += 4.0
    A = rng.normal(size=(len(idf.CONDITIONS),) * 2) * 0.3
    S_a = A @ A.T + np.diag(rng.uniform(0.05, 0.2, len(idf.CONDITIONS)))
    nsd = {c: float(rng.uniform(0.1, 0.3)) for c in COLUMNS}
    return J, S_a, nsd


def _monte_carlo(J, S_a, nsd, free, weights, n=200000, seed=1):
    """The exact fit of ``free`` to its conditions, repeated over noisy readings and wrong
    fixed values: ``C (J_free theta + J_phi phi) = C a`` solved for ``theta``."""
    rng = np.random.default_rng(seed)
    C = idf._selector(free, weights)
    cols = [COLUMNS.index(f) for f in free]
    others = [k for k, c in enumerate(COLUMNS) if c not in free]
    a = rng.multivariate_normal(np.zeros(len(idf.CONDITIONS)), S_a, size=n)
    phi = rng.normal(size=(n, len(others))) * np.array([nsd[COLUMNS[k]] for k in others])
    rhs = (C @ (a.T - J[:, others] @ phi.T))
    theta = np.linalg.solve(C @ J[:, cols], rhs).T
    return np.cov(theta.T)


def test_sandwich_is_the_covariance_of_the_exact_fit():
    J, S_a, nsd = _linear_model(np.random.default_rng(3))
    free = ["s", "R_T", "CO", "R_ha"]                  # C_T fixed, as in the chain
    cov = idf.covariance(J, S_a, COLUMNS, free, nsd)
    mc = _monte_carlo(J, S_a, nsd, free, None)
    assert np.allclose(np.sqrt(np.diag(cov)), np.sqrt(np.diag(mc)), rtol=0.02)


def test_sandwich_with_the_combined_stiffness_condition():
    J, S_a, nsd = _linear_model(np.random.default_rng(4))
    free = ["s", "R_T", "CO", "R_ha"]
    ident = idf.Identifiability(list(idf.CONDITIONS), COLUMNS, J,
                                {f: 0.1 for f in free}, {}, 0, S_a, nsd)
    w = idf.stiffness_weights(ident)
    i_t, i_p = idf.CONDITIONS.index("PTT"), idf.CONDITIONS.index("PP")
    s = COLUMNS.index("s")
    assert math.isclose(w[0] * J[i_t, s] + w[1] * J[i_p, s], 1.0, rel_tol=1e-12)
    cov = idf.covariance(J, S_a, COLUMNS, free, nsd, w)
    mc = _monte_carlo(J, S_a, nsd, free, w)
    assert np.allclose(np.sqrt(np.diag(cov)), np.sqrt(np.diag(mc)), rtol=0.02)
    # a transit time blurred by the wrist diameter: the pulse pressure then carries s
    J[i_t, COLUMNS.index("D:c")] = 30.0
    ident.J = J
    w = idf.stiffness_weights(ident)
    alone = idf.covariance(J, S_a, COLUMNS, free, nsd)
    both = idf.covariance(J, S_a, COLUMNS, free, nsd, w)
    assert both[0, 0] < 0.8 * alone[0, 0]


def test_twin_counts_coverage_and_keeps_fixed_parameters_out():
    recs, truth = {}, {}
    for k in range(20):
        sid = f"S{k}"
        err = 0.05 * (k - 9.5) / 9.5            # errors from -5 % to +5 %
        recs[sid] = {"parameters": {
            "s": {"status": "estimated", "value": 1.0 + err, "sd_ln": 0.02},
            "C_T": {"status": "fixed", "value": 1.0, "sd_ln_if_estimated": 0.6}}}
        truth[sid] = {"s": 1.0, "C_T": 1.3}
    rows = twin.compare(recs, truth)
    assert {r["parameter"] for r in rows} == {"s"}
    d = twin.summary(rows)["s"]
    covered = sum(abs(math.log(1 + 0.05 * (k - 9.5) / 9.5)) <= 1.96 * 0.02 for k in range(20))
    assert d["n"] == 20 and d["coverage"] == covered / 20 and not d["passes"]
    assert twin.fixed_counts(recs) == {"C_T": 20}
