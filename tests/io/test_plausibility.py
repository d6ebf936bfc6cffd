"""Plausibility warnings on every run (cosim/io/limits.py): an inflow or a terminal resistance
in the wrong unit is warned about before the run, and pressures, areas and velocities far
outside any physiological range after it; the warnings name the quantity, the vessel (or the
key) and the likely cause, are printed, and are recorded in summary.json; the status stays
"ok". The shipped scenarios raise none before their run (their runs are checked by the test
that runs them: test_shipped_scenarios_run_without_warnings, and for adan56
tests/io/test_benchmarks_openbf.py)."""

from pathlib import Path

import pytest

from cli_helpers import REPO, summary, tiny, write_scenario
from cosim.io import limits, loader


def test_an_inflow_in_l_per_s_is_warned_about_before_and_after_the_run(cli, tmp_path):
    sc = write_scenario(tmp_path / "proj", tiny(**{"inlet.flow.unit": "l/s"}))
    out = tmp_path / "out"
    code, err = cli("run", sc, "--out", out)
    assert code == 0, err
    s = summary(out)
    assert s["status"] == "ok"
    warned = s["warnings"]
    before = [w for w in warned if w.startswith("inlet (start of vessel 'radial')")]
    assert before and "5000 ml/s" in before[0] and "l/s or m^3/s for ml/s?" in before[0]
    pressure = [w for w in warned if w.startswith("vessel 'radial'") and ": pressure up to" in w]
    area = [w for w in warned if w.startswith("vessel 'radial'") and ": area ratio up to" in w]
    assert pressure and "mmHg" in pressure[0] and "(l/s for ml/s?)" in pressure[0]
    assert area and "x A0" in area[0]
    for w in warned:
        assert f"cosim: warning: {w}" in err


def test_a_terminal_resistance_slip_is_warned_about_before_the_run(cli, tmp_path):
    sc = write_scenario(tmp_path / "proj", tiny(**{"outlet.R_d": "4000 mmHg*s/ml"}))
    out = tmp_path / "out"
    code, err = cli("run", sc, "--out", out)
    assert code == 0, err
    s = summary(out)
    assert s["status"] == "ok"
    first = s["warnings"][0]
    assert first.startswith("the mean inflow 2.56") and "mean pressure of about" in first
    assert "R_p, R_d, R" in first
    assert any(": pressure up to" in w for w in s["warnings"])


def test_a_plausible_run_has_no_warnings(cli, tmp_path):
    out = tmp_path / "out"
    code, err = cli("run", write_scenario(tmp_path / "proj", tiny()), "--out", out)
    assert code == 0 and "warning" not in err, err
    assert summary(out)["warnings"] == []


from cosim.core.errors import InputError

NOT_YET_LOADABLE: dict[str, str] = {}   # a shipped file that cannot load yet: why (strict)


def _shipped(paths):
    return [pytest.param(p, marks=pytest.mark.xfail(reason=NOT_YET_LOADABLE[p], strict=True,
                                                    raises=(InputError, AssertionError)))
            if p in NOT_YET_LOADABLE else p for p in paths]


SHIPPED = sorted(str(p.relative_to(REPO)) for p in (REPO / "scenarios").rglob("*.yaml")
                 if "data" not in p.parts)


# openBF's own files that need openBF's reading say so in a warning (scenarios/openbf/README.md,
# tests/io/test_shipped_benchmarks.py): not a plausibility warning
OPENBF_READING = ("not an openBF key, ignored as openBF ignores it", "times go back at row(s)")


def _plausibility(warnings) -> list:
    return [w for w in warnings if not any(k in w for k in OPENBF_READING)]


@pytest.mark.parametrize("path", _shipped(SHIPPED))
def test_no_shipped_scenario_warns_before_its_run(path):
    scen = loader.load(REPO / path)
    assert _plausibility(getattr(scen, "warnings", [])) == []
    assert limits.flow_warnings(scen.network, scen.period) == []


def test_the_ranges_name_their_sources():
    for name, r in limits.PHYSIOLOGY.items():
        assert r.low < r.high and r.source, name
    assert Path(limits.__file__).read_text().count("Guyton") >= 2


RUN = [p for p in SHIPPED if "adan56" not in p and "circle_of_willis" not in p
       and "closed_loop" not in p]
"""The shipped scenarios run here to their end (seconds each); adan56 (minutes) is run to its
periodic state by tests/io/test_benchmarks_openbf.py, which checks its result the same way
(cosim.io.limits.result_warnings); openBF's circle of Willis (about a minute a cycle here) runs
20 ms in tests/io/test_shipped_benchmarks.py; the closed loop (a minute or more) by
tests/solve/coupling/test_closed_loop.py, which checks its warnings too, and its hepatectomies
(several minutes each to their periodic state) by the hepatectomy comparison
(docs/hepatectomy.md)."""


@pytest.mark.parametrize("path", _shipped(RUN))
def test_shipped_scenarios_run_without_warnings(cli, tmp_path, path):
    out = tmp_path / "out"
    code, err = cli("run", REPO / path, "--out", out, "--no-plots", "--quiet")
    assert code == 0, err
    s = summary(out)
    assert s["status"] == "ok" and _plausibility(s["warnings"]) == [], s["warnings"]
    assert _plausibility(ln for ln in err.splitlines() if "warning" in ln) == []


def test_an_openbf_inflow_slip_names_the_inlet_file(tmp_path):
    import numpy as np
    import yaml
    src = REPO / "scenarios" / "openbf" / "boileau2015" / "cca"
    data = yaml.safe_load((src / "cca.yaml").read_text())
    inlet = data.get("inlet_file", f"{data['project_name']}_inlet.dat")
    q = np.loadtxt(src / inlet)
    q[:, 1] *= 1000.0                     # ml/s read as l/s
    (tmp_path / inlet).write_text("\n".join(f"{t:.6g} {v:.6g}" for t, v in q) + "\n")
    (tmp_path / "cca.yaml").write_text(yaml.safe_dump(data))
    scen = loader.load(tmp_path / "cca.yaml")
    warned = limits.flow_warnings(scen.network, scen.period, "openbf")
    assert len(warned) == 1 and warned[0].startswith("inlet_file (start of vessel ")
    assert "l/min" in warned[0] and "cardiac output" in warned[0]
