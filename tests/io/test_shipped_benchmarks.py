"""The shipped benchmark networks run: every openBF model in scenarios/openbf/ (read unchanged,
with a warning where the file needs openBF's own reading), and the Boileau et al. 2015 cases
with the paper's parameters in scenarios/boileau2015/ (to their periodic state)."""

import json
from pathlib import Path

import numpy as np
import pytest

from cosim.cli import main
from cosim.io import loader
from cosim.solve.observers import StopAtTime
from cosim.solve.run_loop import run

REPO = Path(__file__).resolve().parents[2]
OPENBF = REPO / "scenarios" / "openbf"
PAPER = REPO / "scenarios" / "boileau2015"
REFERENCE = REPO / "tests" / "data" / "boileau2015_cca" / "B3D_commoncarotid.txt"

# what each openBF model needs of openBF's reading (a warning each); the rest read plainly
WARNINGS = {
    "alastruey2007/circle_of_willis.yaml": ["'gamma profile': not an openBF key, ignored",
                                            "times go back at row(s) 15, 86, 91, 96"],
    "matthys2007/invitro_model.yaml": ["'gamma profile': not an openBF key, ignored"],
}
MODELS = sorted(str(p.relative_to(OPENBF)) for p in OPENBF.rglob("*.yaml"))


def test_every_model_of_openbfs_repository_is_shipped():
    assert MODELS == ["alastruey2007/circle_of_willis.yaml", "boileau2015/adan56/adan56.yaml",
                      "boileau2015/cca/cca.yaml", "boileau2015/ibif/ibif.yaml",
                      "boileau2015/uta/uta.yaml", "matthys2007/invitro_model.yaml"]
    assert "0376f4dc266ff0eec83cb1982f38a6f5b64ad2dc" in (OPENBF / "SOURCE_COMMIT.txt").read_text()
    assert "Apache License" in (OPENBF / "LICENSE").read_text()


@pytest.mark.parametrize("model", MODELS)
def test_openbf_model_runs_unchanged(model):
    """Read as openBF reads it, then 20 ms of the run (every vessel, junction and outlet steps;
    a cycle of the 33-vessel circle of Willis takes a minute here)."""
    scen = loader.load(OPENBF / model)
    expected = WARNINGS.get(model, [])
    assert len(scen.warnings) == len(expected), scen.warnings
    for text in expected:
        assert sum(text in w for w in scen.warnings) == 1, (text, scen.warnings)
    res = run(scen.solver(terminals="native"), probes=scen.probes(), stop=StopAtTime(0.02),
              sample_interval=scen.sample_interval)
    assert res.status == "ok", res.stop.reason
    P, Q = res.series.values("P"), res.series.values("Q")
    assert np.all(np.isfinite(P)) and np.all(np.isfinite(Q))
    assert res.series.t[-1] == pytest.approx(0.02, abs=2 * scen.sample_interval)


def test_the_circle_of_willis_inlet_is_read_in_time_order():
    scen = loader.load(OPENBF / "alastruey2007" / "circle_of_willis.yaml")
    raw = np.loadtxt(OPENBF / "alastruey2007" / "circle_of_willis_inlet.dat")
    table = scen.inflow
    assert np.all(np.diff(table.t) > 0) and table.period == pytest.approx(raw[:, 0].max())
    order = np.argsort(raw[:, 0], kind="stable")
    np.testing.assert_allclose(table(raw[order, 0][:-1]), raw[order, 1][:-1], rtol=1e-12)


def test_a_warning_is_on_the_terminal_and_in_the_summary(tmp_path, capsys):
    """The CLI says it (and records it) before the run; a 2-cycle cap keeps this short."""
    src = OPENBF / "matthys2007"
    for f in src.iterdir():
        (tmp_path / f.name).write_text(f.read_text().replace("cycles: 100", "cycles: 2"))
    code = main(["run", str(tmp_path / "invitro_model.yaml"), "--out", str(tmp_path / "out"),
                 "--no-plots", "--terminals", "native"])
    assert code in (0, 3)
    err = capsys.readouterr().err
    assert "cosim: warning: vessel key 'gamma profile': not an openBF key" in err
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert any("gamma profile" in w for w in s["warnings"])


def test_two_rows_at_the_same_time_are_an_error(tmp_path):
    from cosim.core.errors import InputError
    text = (OPENBF / "boileau2015" / "cca" / "cca.yaml").read_text()
    (tmp_path / "cca.yaml").write_text(text)
    (tmp_path / "cca_inlet.dat").write_text("0 1e-6\n0.5 2e-6\n0.4 3e-6\n0.5 4e-6\n1.1 1e-6\n")
    with pytest.raises(InputError, match="given twice"):
        loader.load(tmp_path / "cca.yaml")


@pytest.mark.parametrize("case", ["uta", "ibif"])
def test_paper_parameter_case_reaches_its_periodic_state(case, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(PAPER / f"{case}.yaml"), "--out", str(out), "--no-plots",
                 "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok" and s["warnings"] == []
    P = np.loadtxt(next(out.glob("*_P.csv")), delimiter=",", skiprows=1)[:, 3] / 133.322
    assert 60 < P.min() < P.max() < 140        # mid-length of the first vessel [mmHg]


def test_paper_parameter_carotid_against_the_3d_reference():
    """The paper's carotid (Table III) against Xiao et al.'s 3-D solution, with the metric of
    tests/io/test_benchmarks_openbf.py: about 0.6 % (P) and 0.5 % (Q) of the range."""
    scen = loader.load(PAPER / "cca.yaml")
    res = run(scen.solver(), probes=scen.probes(), stop=scen.stop,
              sample_interval=scen.sample_interval, period=scen.period)
    assert res.stop.converged
    sl = res.last_cycle()
    t = res.series.t[sl] - res.series.t[sl][0]
    j = [p.name for p in res.probes].index("common_carotid_artery@x2")
    P = res.series.values("P")[sl, j] / 1e3
    Q = res.series.values("Q")[sl, j] * 1e6
    ref = np.loadtxt(REFERENCE)
    T = scen.period
    shifts = np.arange(0.0, T, 1e-3)
    errs = [np.sqrt(np.mean((np.interp((ref[:, 0] + s) % T, t, Q) - ref[:, 2]) ** 2))
            for s in shifts]
    s_best = shifts[int(np.argmin(errs))]
    e_q = min(errs) / np.ptp(ref[:, 2])
    e_p = np.sqrt(np.mean((np.interp((ref[:, 0] + s_best) % T, t, P) - ref[:, 1]) ** 2)) \
        / np.ptp(ref[:, 1])
    assert e_p < 0.008 and e_q < 0.007, (e_p, e_q)
    assert abs(P.min() - ref[:, 1].min()) < 0.1           # diastolic P_d, kPa


@pytest.mark.parametrize("paper,vessel,openbf,label,stiffer", [
    ("cca", 0, "boileau2015/cca/cca.yaml", 0, 1.026),
    ("uta", 0, "boileau2015/uta/uta.yaml", 0, 1.010),
    ("ibif", 0, "boileau2015/ibif/ibif.yaml", 0, 1.122),
    ("ibif", 1, "boileau2015/ibif/ibif.yaml", 1, 1.127)])
def test_openbfs_walls_against_the_papers(paper, vessel, openbf, label, stiffer):
    """The stiffness factors scenarios/boileau2015/README.md and docs/solver.md quote; the
    zero-pressure areas agree."""
    mine = loader.load(PAPER / f"{paper}.yaml").vessels[vessel].law
    theirs = loader.load(OPENBF / openbf).vessels[label].law
    assert theirs.k[0] / mine.k[0] == pytest.approx(stiffer, abs=1e-3)
    a0_mine = (np.sqrt(mine.A0[0]) - mine.P0[0] / mine.k[0]) ** 2      # area at P = 0
    assert a0_mine == pytest.approx(theirs.A0[0], rel=5e-4)
