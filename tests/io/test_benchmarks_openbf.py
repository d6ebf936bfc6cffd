"""Boileau et al. 2015 benchmarks through openBF's own network files (scenarios/openbf/)."""

from pathlib import Path

import numpy as np
import pytest

from cosim.io import loader
from cosim.io.limits import result_warnings
from cosim.solve.run_loop import run

REPO = Path(__file__).resolve().parents[2]
MODELS = REPO / "scenarios" / "openbf" / "boileau2015"
REFERENCE = REPO / "tests" / "data" / "boileau2015_cca" / "B3D_commoncarotid.txt"


def _run(name, terminals=None):
    scen = loader.load(MODELS / name / f"{name}.yaml")
    res = run(scen.solver(terminals=terminals), probes=scen.probes(), stop=scen.stop,
              sample_interval=scen.sample_interval, period=scen.period)
    return scen, res


def test_common_carotid_against_3d_reference():
    """After phase alignment of the last cycle, RMS errors at mid-length <= 2 % of the range
    for pressure and for flow (openBF: 0.6 % and 0.5 %). The figures docs/solver.md quotes
    are checked to their last digit: 0.28 % (P) and 0.40 % (Q) with both aligned on the flow,
    0.22 % for P aligned on itself."""
    scen, res = _run("cca")
    assert res.stop.converged
    sl = res.last_cycle()
    t = res.series.t[sl] - res.series.t[sl][0]
    j = [p.name for p in res.probes].index("common_carotid_artery@x2")
    P = res.series.values("P")[sl, j] / 1e3          # kPa
    Q = res.series.values("Q")[sl, j] * 1e6          # ml/s
    ref = np.loadtxt(REFERENCE)
    T = scen.period
    # align on the flow waveform, then compare both with that shift
    shifts = np.arange(0.0, T, 1e-3)
    errs_q = [np.sqrt(np.mean((np.interp((ref[:, 0] + s) % T, t, Q) - ref[:, 2]) ** 2)) for s in shifts]
    s_best = shifts[int(np.argmin(errs_q))]
    e_q = min(errs_q) / np.ptp(ref[:, 2])
    e_p = np.sqrt(np.mean((np.interp((ref[:, 0] + s_best) % T, t, P) - ref[:, 1]) ** 2)) / np.ptp(ref[:, 1])
    assert e_p < 0.006 and e_q < 0.005, (e_p, e_q)   # the issue asks 2 %; openBF reaches this
    errs_p = [np.sqrt(np.mean((np.interp((ref[:, 0] + s) % T, t, P) - ref[:, 1]) ** 2))
              for s in shifts]
    e_p_own = min(errs_p) / np.ptp(ref[:, 1])
    quoted = {"P": 0.28, "Q": 0.40, "P aligned on itself": 0.22}     # docs/solver.md, in %
    got = {"P": 100 * e_p, "Q": 100 * e_q, "P aligned on itself": 100 * e_p_own}
    assert all(abs(got[k] - quoted[k]) <= 0.005 for k in quoted), (got, quoted)
    # the 3-D cycle starts about 0.056 s later than ours (as the FV reference's does)
    assert 0.0 <= s_best < 0.15, s_best


@pytest.mark.slow
@pytest.mark.parametrize("name", ["uta", "ibif", "adan56"])
def test_openbf_networks_reach_a_periodic_state(name):
    # adan56's 40 outlets run as native terminals here, to keep CI short: FMU terminals are
    # shown equal to native ones on cca, uta and ibif (tests/solve/coupling/test_fmu_terminals.py)
    scen, res = _run(name, terminals="native" if name == "adan56" else None)
    assert res.status == "ok" and res.stop.converged, res.stop.reason
    assert result_warnings(res) == []       # nothing far outside physiology (cosim/io/limits.py)
    P = res.series.values("P")
    assert np.all(np.isfinite(P))
    # physiological mean pressures at the inlet vessel (40 .. 150 mmHg)
    j = [p.name for p in res.probes].index(f"{scen.vessels[0].name}@x2")
    mean = P[res.last_cycle(), j].mean() / 133.322
    assert 40 < mean < 150, mean
