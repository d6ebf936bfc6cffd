"""The splanchnic-fed liver in the small open-loop network
(scenarios/paper_abdominal_aorta_liver_splanchnic.yaml): the abdominal aorta's hepatic,
superior mesenteric and splenic arteries; the gut and spleen drain into a 1-D portal vein that
delivers its flow to the liver, whose portal pressure is an output. One run to the periodic
state, then the ranges of a healthy adult (portal pressure 5-10 mmHg, hepatic-artery flow
forward over the whole cycle; data/hepatectomy/physiology_intact.csv)."""

import json
from pathlib import Path

import pytest

from cosim.cli import main

from coupling_helpers import csv_columns

REPO = Path(__file__).resolve().parents[3]
SCENARIO = REPO / "scenarios" / "paper_abdominal_aorta_liver_splanchnic.yaml"
MMHG = 133.322387415
ML_MIN = 1e-6 / 60


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("splanchnic_open")
    assert main(["run", str(SCENARIO), "--out", str(out), "--no-plots", "--quiet"]) == 0
    return out


def test_it_reaches_its_periodic_state(run):
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["stop_reason"].startswith("periodic state")
    assert summary["warnings"] == []


def test_the_gut_delivers_a_physiological_portal_vein(run):
    liver = csv_columns(run / "component_liver.csv")
    gut = csv_columns(run / "component_splanchnic.csv")
    assert 5 <= liver["P_pv"].mean() / MMHG <= 10                     # portal pressure
    # the liver receives what the gut and spleen drain (the portal vein stores no net volume
    # over a periodic cycle)
    assert liver["Q_pv"].mean() == pytest.approx(gut["Q_pv_out"].mean(), rel=2e-3)
    assert 500 * ML_MIN <= liver["Q_pv"].mean() <= 1300 * ML_MIN
    # the portal pressure sits between the gut's venous pressure and the hepatic vein's
    assert gut["P_v_gut"].mean() > liver["P_pv"].mean() > liver["P_v"].mean()


def test_the_hepatic_artery_is_forward_over_the_whole_cycle(run):
    liver = csv_columns(run / "component_liver.csv")
    assert liver["Q_a"].min() > 0
    for x in ("x0", "x2", "x4"):
        assert csv_columns(run / "hepatic_artery_Q.csv")[x].min() > 0, x
    share = liver["Q_a"].mean() / (liver["Q_a"].mean() + liver["Q_pv"].mean())
    assert 0.15 <= share <= 0.35                       # 20-30 % of the hepatic inflow, about
