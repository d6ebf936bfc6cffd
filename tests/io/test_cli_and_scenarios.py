"""The command line, scenario files and their validation, outputs on disk."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.io import loader
from cosim.cli import main
from cosim.core.errors import InputError
from tiny_scenario import TINY, write_inflow

REPO = Path(__file__).resolve().parents[2]

def _one_error(err: str) -> bool:
    """One error line (after the line naming the scenario that every run prints first)."""
    lines = err.splitlines()
    return len(lines) == 2 and lines[0].startswith("cosim ") and lines[1].startswith("cosim: error")


def write(tmp_path, data, name="s.yaml"):
    write_inflow(tmp_path)
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def test_version_and_help():
    out = subprocess.run([sys.executable, "-m", "cosim.cli", "--version"], capture_output=True,
                         text=True)
    assert out.returncode == 0 and out.stdout.startswith("cosim ")
    out = subprocess.run([sys.executable, "-m", "cosim.cli", "--help"], capture_output=True,
                         text=True)
    assert out.returncode == 0 and "run" in out.stdout and "benchmark" in out.stdout


def test_run_writes_waveforms_summary_and_plot(tmp_path, capsys):
    sc = write(tmp_path, TINY)
    out = tmp_path / "out"
    assert main(["run", str(sc), "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    for q in "PQAu":
        assert f"radial_{q}.csv" in names
    assert "probe_mid.csv" in names and "summary.json" in names and "waveforms.png" in names
    P = np.loadtxt(out / "radial_P.csv", delimiter=",", skiprows=1)
    header = (out / "radial_P.csv").read_text().splitlines()[0]
    assert header == "t,x0,x1,x2,x3,x4"
    assert P.shape[1] == 6 and P[-1, 0] - P[0, 0] == pytest.approx(0.8)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok" and s["cycles_run"] == pytest.approx(2.0)
    assert s["counters"]["steps"] > 0 and s["versions"]["cosim"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.tmp")]


def test_periodic_stop_reports_the_change(tmp_path):
    data = dict(TINY, run={"periodic": {"tolerance": 1e-2, "max_cycles": 20},
                           "sample_interval": "2 ms"})
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path, data)), "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["periodic_state_reached"] and s["cycle_to_cycle_change"] <= 1e-2
    hist = s["cycle_to_cycle_history"]
    assert len(hist) >= 1 and hist[-1] <= 1e-2


@pytest.mark.parametrize("mutate,expect", [
    (lambda d: d["vessels"][0].update(radiuss="2 mm"), ["vessels[0].radiuss", "unknown key",
                                                        "did you mean 'radius'"]),
    (lambda d: d["vessels"][0].update(length="5 kg"), ["vessels[0].length", "wrong unit"]),
    (lambda d: d["vessels"][0].pop("dx"), ["vessels[0].dx", "missing"]),
    (lambda d: d["outlet"].update(type="windkessel"), ["outlet.type", "allowed", "rcr"]),
    (lambda d: d["outlet"].update(Rp="1"), ["outlet.Rp", "unknown key", "R_p"]),
    (lambda d: d["outlet"].update(C="-1 ml/mmHg"), ["outlet.C", "positive"]),
    (lambda d: d["vessels"][0].update(dx="10 cm"), ["dx is larger than the vessel"]),
    (lambda d: d["run"].update(t_end="1 s"), ["run", "exactly one stopping rule"]),
    (lambda d: d.update(colour="red"), ["colour", "unknown key", "allowed keys here"]),
    (lambda d: d["probes"][0].update(x="9 cm"), ["probes[0].x", "outside the vessel"]),
])
def test_bad_scenarios_give_one_clear_message(tmp_path, capsys, mutate, expect):
    data = yaml.safe_load(yaml.safe_dump(TINY))
    mutate(data)
    sc = write(tmp_path, data)
    out = tmp_path / "out"
    assert main(["run", str(sc), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and _one_error(err)
    assert str(sc) in err
    for e in expect:
        assert e in err, err
    # nothing ran: the output folder holds the summary of the refusal only
    assert {p.name for p in out.iterdir()} == {"summary.json", ".cosim-run.json"}
    assert json.loads((out / "summary.json").read_text())["status"] == "input_error"


def test_bad_inflow_table_in_a_scenario(tmp_path, capsys):
    sc = write(tmp_path, TINY)
    (tmp_path / "q.csv").write_text("0,1\n0.5,2\n0.4,1\n")
    assert main(["run", str(sc), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "q.csv" in err and "not strictly increasing at row 3" in err


def test_failed_run_leaves_complete_files_only(tmp_path, capsys):
    """A vein that collapses: exit 1, a summary saying so and the samples until then, no
    last-cycle files, no temporary folder."""
    data = yaml.safe_load(yaml.safe_dump(TINY))
    data["vessels"][0] = {"name": "jugular", "law": "vein", "length": "5 cm", "radius": "4 mm",
                          "K": "30 Pa", "dx": "2.5 mm"}
    data["inlet"] = {"type": "flow", "flow": -1e-4}
    data["outlet"] = {"type": "closed"}
    data["run"]["period"] = "0.8 s"
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path, data)), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "jugular" in err and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "jugular" in s["error"]
    assert not (out / "jugular_P.csv").exists()
    assert (out / "probe_mid.csv").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.tmp")]


@pytest.mark.parametrize("path", sorted((REPO / "scenarios").glob("*.yaml")))
def test_shipped_scenarios_validate(path):
    scen = loader.load(path)
    assert scen.solver().off[-1] > 0


def test_units_are_converted_at_the_edge():
    from cosim.core.units import to_si
    assert to_si("120 mmHg", "Pa") == pytest.approx(120 * 133.322387415)
    assert to_si("4e5 dyn/cm^3", "Pa/m") == pytest.approx(4e6)
    assert to_si("5 cm", "m") == pytest.approx(0.05)
    assert to_si(3.0, "m") == 3.0
    assert to_si("2 ml/s", "m^3/s") == pytest.approx(2e-6)
    with pytest.raises(InputError, match="wrong unit"):
        to_si("2 s", "m")


@pytest.mark.parametrize("path", sorted((REPO / "scenarios" / "openbf").rglob("*.yaml")))
def test_shipped_openbf_networks_load(path):
    scen = loader.load(path)
    assert scen.network.vessels and scen.stop.metric == "rms_mmHg"


NETWORK = {
    "name": "net",
    "vessels": [
        {"name": "p", "from": "in", "to": "j", "length": "5 cm", "radius": "3 mm",
         "beta": "2e7 Pa/m", "dx": "2.5 mm"},
        {"name": "d1", "from": "j", "to": "o1", "length": "5 cm", "radius": "2 mm",
         "beta": "3e7 Pa/m", "dx": "2.5 mm"},
        {"name": "d2", "from": "j", "to": "o2", "length": "5 cm", "radius": "2 mm",
         "beta": "3e7 Pa/m", "dx": "2.5 mm"}],
    "nodes": {"in": {"type": "flow", "flow": {"table": "q.csv", "unit": "ml/s"}},
              "o1": {"type": "rcr", "R_p": "1 mmHg*s/ml", "R_d": "8 mmHg*s/ml", "C": "0.01 ml/mmHg"},
              "o2": {"type": "resistance", "R": "9 mmHg*s/ml"}},
    "probes": [{"name": "d1mid", "vessel": "d1", "x": "2.5 cm"}],
    "run": {"cycles": 1, "sample_interval": "2 ms"},
}


def test_network_scenario_runs(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path, NETWORK)), "--out", str(out), "--quiet"]) == 0
    for v in ("p", "d1", "d2"):
        assert (out / f"{v}_Q.csv").exists()
    Q = {v: np.loadtxt(out / f"{v}_Q.csv", delimiter=",", skiprows=1) for v in ("p", "d1", "d2")}
    # flow splits at the junction: Q_p(L) = Q_d1(0) + Q_d2(0), sample by sample
    np.testing.assert_allclose(Q["p"][:, 5], Q["d1"][:, 1] + Q["d2"][:, 1], rtol=1e-9, atol=1e-14)
    s = json.loads((out / "summary.json").read_text())
    assert s["network"] == {"vessels": 3, "junctions": 1, "cells": 60}


@pytest.mark.parametrize("mutate,expect", [
    (lambda d: d["nodes"].pop("o2"), ["node 'o2' has no condition", "d2"]),
    (lambda d: (d["vessels"][2].update({"from": "x"}), d["nodes"].update(x={"type": "closed"})),
     ["vessel 'd2' is not connected"]),
    (lambda d: d["nodes"].update(j={"type": "closed"}), ["junction", "takes no condition"]),
    (lambda d: d["vessels"][1].pop("to"), ["vessels[1].to", "missing"]),
    (lambda d: d["probes"][0].pop("vessel"), ["probes[0].vessel", "must name its vessel"]),
    (lambda d: d["nodes"]["o1"].update(type="wk3"), ["nodes.o1.type", "allowed"]),
])
def test_bad_network_scenarios(tmp_path, capsys, mutate, expect):
    data = yaml.safe_load(yaml.safe_dump(NETWORK))
    mutate(data)
    assert main(["run", str(write(tmp_path, data)), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert _one_error(err)
    for e in expect:
        assert e in err, err


def _openbf(tmp_path, vessel_extra=None, top_extra=None):
    (tmp_path / "x_inlet.dat").write_text("0 1e-6\n0.5 3e-6\n1.0 1e-6\n")
    v = {"label": "a", "sn": 1, "tn": 2, "L": 0.05, "E": "400.0e3", "R0": 0.003,
         "R1": 1e8, "R2": 1e9, "Cc": 1e-10}
    v.update(vessel_extra or {})
    v = {k: val for k, val in v.items() if val is not None}
    d = {"project_name": "x", "blood": {"rho": 1060.0, "mu": 4e-3},
         "solver": {"Ccfl": 0.9, "cycles": 3, "jump": 100, "convergence_tolerance": 1.0},
         "network": [v]}
    d.update(top_extra or {})
    p = tmp_path / "x.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_openbf_file_details(tmp_path):
    from cosim.io.openbf import load as load_openbf
    scen = load_openbf(_openbf(tmp_path, {"gamma profile": 9, "M": 3}))
    v = scen.vessels[0]
    assert v.n_cells == 50                                # max(M, 5, ceil(1000 L))
    assert any("gamma profile" in n and "gamma_profile" in n for n in scen.warnings)
    assert scen.friction["a"] == pytest.approx(8 * np.pi * 4e-3 / 1060)   # default profile 2
    h0 = 0.003 * (0.2802 * np.exp(-505.3 * 0.003) + 0.1324 * np.exp(-11.14 * 0.003))
    beta = 4 / 3 * np.sqrt(np.pi) * 4e5 * h0 / (np.pi * 0.003**2)
    assert v.law.k[0] == pytest.approx(beta)
    scen = load_openbf(_openbf(tmp_path, {"R2": None, "R1": 1e9}))
    assert any("R2 = R1 - rho c0/A0" in n for n in scen.notes)


def test_openbf_unsupported_key_is_an_error(tmp_path, capsys):
    p = _openbf(tmp_path, {"inlet_impedance_matching": True})
    assert main(["run", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "inlet_impedance_matching" in err and "not supported" in err


def test_a_failed_run_replaces_an_earlier_runs_files(tmp_path, capsys):
    """The output folder holds one run's files: a failed run into the folder of a successful
    one leaves no stale waveforms beside its failure summary."""
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path, TINY)), "--out", str(out), "--quiet"]) == 0
    assert (out / "radial_P.csv").exists()
    data = yaml.safe_load(yaml.safe_dump(TINY))
    data["vessels"][0] = {"name": "jugular", "law": "vein", "length": "5 cm", "radius": "4 mm",
                          "K": "30 Pa", "dx": "2.5 mm"}
    data["inlet"] = {"type": "flow", "flow": -5e-6}     # drains the vein until it collapses
    data["outlet"] = {"type": "closed"}
    data["run"]["period"] = "0.8 s"
    data["run"]["initial_state"] = "rest"
    assert main(["run", str(write(tmp_path, data, "f.yaml")), "--out", str(out), "--quiet"]) == 1
    names = {p.name for p in out.iterdir()}
    assert "radial_P.csv" not in names and "waveforms.png" not in names
    assert "probe_jugular_x2.csv" in names      # the standard probes, up to the failure
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed"
    assert "vein collapsed" in s["error"]
    rows = np.loadtxt(out / "probe_jugular@x2.csv".replace("@", "_"), delimiter=",", skiprows=1)
    t_fail = float(s["error"].split("t = ")[1].split(" ")[0])
    assert len(rows) > 100 and np.all(np.isfinite(rows)) and rows[-1, 0] <= t_fail


def test_output_folder_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    assert main(["run", str(write(tmp_path, TINY)), "--out", str(f / "sub")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "cannot create the output folder" in err
    assert main(["run", str(write(tmp_path, TINY)), "--out", str(f)]) == 2
    assert "is a file" in capsys.readouterr().err


@pytest.mark.parametrize("mutate,expect", [
    (lambda d: d.update(numerics={"dt": "-1 ms"}), ["numerics.dt", "greater than 0"]),
    (lambda d: d["run"].update(sample_interval="0.3 ms"), ["run.sample_interval", "divisor"]),
    (lambda d: d["run"].update(sample_interval=0), ["run.sample_interval", "greater than 0"]),
])
def test_run_and_numerics_errors_name_file_and_key(tmp_path, capsys, mutate, expect):
    data = yaml.safe_load(yaml.safe_dump(TINY))
    mutate(data)
    sc = write(tmp_path, data)
    assert main(["run", str(sc), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert str(sc) in err and _one_error(err)
    for e in expect:
        assert e in err, err
