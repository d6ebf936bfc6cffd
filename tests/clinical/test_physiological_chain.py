"""The physiological chain end to end: one subject calibrated, the guard, identifiability,
held-out readings, the liver FMU, and `cosim calibrate --chain physiological` on two subjects."""
import math
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.clinical import cohort
from cosim.clinical.physiological import chain

MMHG = 133.322387415
LMIN = 1e-3 / 60
REPO = Path(__file__).resolve().parents[2]
PHYSIO = REPO / "data" / "cohort" / "physiological_cohort.csv"
BUNDLED = REPO / "data" / "cohort" / "synthetic_cohort.csv"


@pytest.fixture(scope="module")
def record():
    return chain.calibrate_subject(cohort.load(PHYSIO).subject("PHY04"))


def test_the_calibrated_subject_is_human(record):
    s = record["sites"]
    mid = {k: (s["SBP"][k] + s["DBP"][k]) / 2 for k in ("simulated", "measured")}
    assert abs(mid["simulated"] - mid["measured"]) < 0.5 * MMHG       # fitted exactly
    # the pulse pressure is not (C_T is fixed, s weighs it against the transit time)
    assert abs(s["SBP"]["simulated"] - s["SBP"]["measured"]) < 5 * MMHG
    assert abs(s["DBP"]["simulated"] - s["DBP"]["measured"]) < 5 * MMHG
    lo, hi = record["pressure_range"]
    assert 40 * MMHG <= lo and hi <= 200 * MMHG
    lv = record["liver"]
    assert lv["Q_a_min"] > 0 and 0.55 <= lv["RI"] <= 0.8
    assert 0.8 * LMIN <= lv["total"] <= 1.6 * LMIN
    assert 5 * MMHG <= lv["P_pv"] <= 12 * MMHG          # an output of the liver, not the CVP
    assert 4 < record["wave_speed"]["descending_aorta"] < 10
    assert record["status"] == "ok", record["flags"]


def test_the_liver_fmu_agrees_with_the_one_dimensional_model(record):
    fmu = record["liver"]["fmu"]
    assert fmu["model"] == "Cosim.Organs.Liver"
    assert math.isclose(fmu["Q_a"], record["liver"]["Q_a"], rel_tol=0.02)
    assert fmu["balance"] < 1e-5


def test_parameters_the_readings_cannot_identify_are_fixed(record):
    par = record["parameters"]
    assert par["R_pv"]["status"] == "fixed" and par["R_pv"]["sd_ln_if_estimated"] is None
    assert par["R_l"]["status"] == "fixed" and par["k_ha"]["status"] == "fixed"
    for name in ("s", "R_T", "CO", "R_ha"):
        assert par[name]["status"] == "estimated" and 0 < par[name]["sd_ln"] < 0.3, name
    # the compliance: the cuff's pulse pressure knows less of it than the population does
    assert par["C_T"]["status"] == "fixed" and par["C_T"]["sd_ln_if_estimated"] > 0.25
    ident = record["identifiability"]
    J = dict(zip(ident["rows"], ident["J"]))
    cols = ident["columns"]
    # the wrist diameter moves the transit time (a simulated nuisance, in the intervals)
    assert abs(J["PTT"][cols.index("D:c")]) > 0.2 * abs(J["PTT"][cols.index("s")])
    w_T, w_PP = ident["stiffness_condition_weights"]      # s from transit time and PP
    assert math.isclose(w_T * J["PTT"][cols.index("s")] + w_PP * J["PP"][cols.index("s")], 1.0,
                        rel_tol=1e-9)


def test_held_out_readings_are_predicted_not_fitted(record):
    held = record["held_out"]
    assert {"c.PS", "g.PS", "ha.RI", "e.PP"} <= set(held)
    assert all(not record["sites"][k]["fitted"] for k in held if k in record["sites"])
    assert record["held_out_median_abs_error"] < 0.25


def test_cli_physiological_chain_writes_its_report(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["calibrate", str(PHYSIO), "--out", str(out), "--subjects", "PHY04,PHY06",
                 "--workers", "1", "--chain", "physiological"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "physiological chain: 2 calibrated" in err
    for name in ("physiological.csv", "sites.csv", "identifiability.csv", "twin.csv",
                 "report.md", "subjects/PHY04.json", "figures/physiological_waveforms.png"):
        assert (out / name).is_file(), name
    report = (out / "report.md").read_text()
    assert "SYNTHETIC" in report and "Twin experiment" in report and "held-out" in report
    assert "MRE" in report                          # the paper's check, with its caveat


def test_paper_chain_is_still_selectable(tmp_path, capsys):
    code = main(["calibrate", str(BUNDLED), "--out", str(tmp_path / "o"), "--subjects", "NOPE",
                 "--chain", "paper"])
    assert code == 2 and "--subjects: no such subject" in capsys.readouterr().err
