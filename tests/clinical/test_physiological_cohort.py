"""The forward-model cohort: readable by both chains, regenerated from its seed, with its truth."""
from pathlib import Path

from cosim.clinical import cohort
from cosim.clinical.physiological import synthetic

REPO = Path(__file__).resolve().parents[2]
PHYSIO = REPO / "data" / "cohort" / "physiological_cohort.csv"


def test_the_cohort_file_loads_with_the_hepatic_doppler_columns():
    c = cohort.load(PHYSIO)
    assert c.synthetic and len(c.subjects) == 33 and not c.errors
    s = c.subject("PHY01")
    for k in ("ha.PS", "ha.MV", "ha.RI", "ha.D", "pv.MV", "pv.D", "e.PP", "PTT_dc"):
        assert s.get(k) is not None, k
    assert 0.3 < s["ha.RI"] < 1.0 and 0.005 < s["pv.D"] < 0.02


def test_truth_file_has_every_subject():
    truth = synthetic.read_truth(synthetic.truth_path(PHYSIO))
    assert sorted(truth) == sorted(s.id for s in cohort.load(PHYSIO).subjects)
    assert set(truth["PHY01"]) == set(synthetic.TRUTH)


def test_the_generator_reproduces_the_first_subject(tmp_path):
    synthetic.main(["--n", "1", "--out", str(tmp_path)])
    row = [ln for ln in (tmp_path / "physiological_cohort.csv").read_text().splitlines()
           if ln.startswith("PHY01")]
    ref = [ln for ln in PHYSIO.read_text().splitlines() if ln.startswith("PHY01")]
    assert row == ref
    t = [ln for ln in (tmp_path / "physiological_cohort_truth.csv").read_text().splitlines()
         if ln.startswith("PHY01")]
    assert t == [ln for ln in synthetic.truth_path(PHYSIO).read_text().splitlines()
                 if ln.startswith("PHY01")]


def test_the_model_error_cohort_is_made_by_a_richer_model():
    import numpy as np
    subj, _, p = synthetic.draw(np.random.default_rng(5), "X")
    neutral = {"vessel_factors": {}, "ejection_scale": 1.0}
    me = synthetic.richer(np.random.default_rng(6))
    assert me["ejection_scale"] != 1.0 and len(set(me["vessel_factors"].values())) > 2
    a = synthetic.simulate(subj, p)[2]
    b = synthetic.simulate(subj, p, neutral)[2]       # neutral factors: the calibrated model
    c = synthetic.simulate(subj, p, me)[2]
    for k in ("SBP", "DBP", "PTT_dc", "ha.RI"):
        assert abs(a[k] - b[k]) <= 1e-9 * abs(a[k]), k
    assert abs(c["PTT_dc"] - a["PTT_dc"]) > 5e-4 or abs(c["SBP"] - a["SBP"]) > 400


def test_the_bundled_model_error_cohort_is_regenerated(tmp_path):
    bundled = REPO / "data" / "cohort" / "model_error_cohort.csv"
    assert len(cohort.load(bundled).subjects) == 33
    synthetic.main(["--n", "1", "--model-error", "--out", str(tmp_path)])
    for name in ("model_error_cohort.csv", "model_error_cohort_truth.csv"):
        row = [ln for ln in (tmp_path / name).read_text().splitlines() if ln.startswith("MER01")]
        ref = [ln for ln in (bundled.parent / name).read_text().splitlines()
               if ln.startswith("MER01")]
        assert row == ref and row, name
