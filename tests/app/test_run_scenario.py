"""`run_scenario(path, out, ...)` is `cosim run` from Python: the same files, the same
summary, the same messages (raised as CosimError subclasses instead of printed); and both
kinds of scenario file are one protocol."""

import json
import shutil
from pathlib import Path

import pytest
import yaml

import cosim
from cosim.app.run_scenario import RunOutcome, run_scenario
from cosim.cli import main
from cosim.core.errors import CosimError, InputError, NumericalError
from cosim.io import loader
from cosim.io.scenario_protocol import Scenario
from tiny_scenario import TINY, write_inflow

REPO = Path(__file__).resolve().parents[2]
# (the summary keys that differ from run to run: wall times, the machine's thread choice)
VARYING = {"wall_time_s", "phases_wall_s", "counters"}


def _scenario(folder: Path, data: dict | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    write_inflow(folder)
    path = folder / "s.yaml"
    path.write_text(yaml.safe_dump(data or {**TINY, "output": {"plots": False}},
                                   sort_keys=False))
    return path


def _files(out: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())
            if p.name not in ("summary.json", ".cosim-run.json")}


def _stable(summary: dict) -> dict:
    s = {k: v for k, v in summary.items() if k not in VARYING}
    s["scenario"] = Path(s["scenario"]).name
    return s


def _cli_error(capsys, *args) -> tuple[int, str]:
    code = main(["run", *map(str, args), "--quiet"])
    err = capsys.readouterr().err
    return code, err


def test_the_files_and_summary_are_those_of_cosim_run(tmp_path, capsys):
    sc = _scenario(tmp_path / "proj")
    assert main(["run", str(sc), "--out", str(tmp_path / "cli"), "--quiet"]) == 0
    capsys.readouterr()
    outcome = run_scenario(sc, tmp_path / "api")
    assert isinstance(outcome, RunOutcome)
    assert (outcome.status, outcome.exit_code, outcome.interrupted_during) == ("ok", 0, None)
    cli_files, api_files = _files(tmp_path / "cli"), _files(tmp_path / "api")
    assert cli_files == api_files and "probe_mid.csv" in api_files    # byte for byte
    cli_sum = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert _stable(outcome.summary) == _stable(cli_sum)
    assert outcome.summary["status"] == "ok" and outcome.summary["exit_code"] == 0
    assert {p.name for p in outcome.files} == set(api_files) | {"summary.json"}
    assert outcome.result.series.n == outcome.summary["samples"]
    assert capsys.readouterr().err == ""            # silent by default


def test_the_package_exports_it_lazily():
    assert cosim.run_scenario is run_scenario
    assert "run_scenario" in dir(cosim) and "RunOutcome" in dir(cosim)


@pytest.mark.parametrize("case", ["bad_value", "unknown_key", "missing_file"])
def test_a_bad_scenario_raises_the_message_cosim_run_prints(tmp_path, capsys, case):
    data = {**TINY, "output": {"plots": False}}
    if case == "bad_value":
        data = {**data, "blood": {"rho": "0 kg/m^3", "mu": "4 mPa*s"}}
    elif case == "unknown_key":
        data = {**data, "run": {**data["run"], "cylces": 3}}
    sc = _scenario(tmp_path / "proj", data)
    if case == "missing_file":
        sc = tmp_path / "proj" / "nope.yaml"
    code, printed = _cli_error(capsys, sc, "--out", tmp_path / "cli")
    assert code == 2
    with pytest.raises(InputError) as err:
        run_scenario(sc, tmp_path / "api")
    assert isinstance(err.value, CosimError)
    assert f"cosim: error: {err.value}\n" in printed
    assert str(sc) in str(err.value)
    for out in ("cli", "api"):      # each left its summary.json, status input_error
        s = json.loads((tmp_path / out / "summary.json").read_text())
        assert s["status"] == "input_error" and s["exit_code"] == 2
        assert s["error"] == str(err.value)


def test_a_refused_output_folder_raises_the_same_message(tmp_path, capsys):
    sc = _scenario(tmp_path / "proj")
    for out in ("cli", "api"):
        (tmp_path / out).mkdir()
        (tmp_path / out / "notes.txt").write_text("mine")
    code, printed = _cli_error(capsys, sc, "--out", tmp_path / "cli")
    assert code == 2
    with pytest.raises(InputError) as err:
        run_scenario(sc, tmp_path / "api")
    assert f"cosim: error: {str(err.value).replace(str(tmp_path / 'api'), str(tmp_path / 'cli'))}" \
        in printed
    assert "notes.txt" in str(err.value)
    assert sorted(p.name for p in (tmp_path / "api").iterdir()) == ["notes.txt"]   # untouched


def test_should_stop_ends_the_run_with_its_samples(tmp_path):
    sc = _scenario(tmp_path / "proj", {**TINY, "output": {"plots": False},
                                        "run": {"t_end": "100 s", "sample_interval": "2 ms"}})
    asked = []

    def should_stop():
        asked.append(1)
        return "a test's request" if len(asked) > 3 else None

    outcome = run_scenario(sc, tmp_path / "out", should_stop=should_stop)
    assert outcome.status == "interrupted" and outcome.exit_code == 130
    assert outcome.interrupted_during == "the run"
    assert "interrupted by a test's request" in outcome.stop_reason
    s = outcome.summary
    assert s["status"] == "interrupted" and 0 < s["samples"] < 50000
    rows = (tmp_path / "out" / "probe_mid.csv").read_text().splitlines()
    assert len(rows) - 1 == s["samples"]


def test_both_scenario_kinds_are_the_protocol(tmp_path):
    cosim_scen = loader.load(REPO / "scenarios" / "single_artery_cca.yaml")
    openbf_scen = loader.load(REPO / "scenarios" / "openbf" / "boileau2015" / "cca" / "cca.yaml")
    for scen, fmt, time_key in ((cosim_scen, "cosim", "run.periodic.max_cycles"),
                                (openbf_scen, "openbf", "solver.cycles")):
        assert isinstance(scen, Scenario)
        assert scen.format == fmt
        key, cells = scen.size_keys()
        assert key == time_key and len(cells) == len(scen.vessels)
        assert scen.components == {} and scen.limits is True
        with pytest.raises(InputError) as err:
            with scen.located():
                raise InputError("an FMU's complaint", key="x")
        assert str(scen.path) in str(err.value)


def test_an_openbf_file_runs_as_cosim_run_runs_it(tmp_path, capsys):
    src = REPO / "scenarios" / "openbf" / "boileau2015" / "cca"
    shutil.copytree(src, tmp_path / "cca")
    sc = next((tmp_path / "cca").glob("*.yaml"))
    outcome = run_scenario(sc, tmp_path / "api", plots=False)
    assert main(["run", str(sc), "--out", str(tmp_path / "cli"), "--quiet", "--no-plots"]) \
        == outcome.exit_code
    assert _files(tmp_path / "cli") == _files(tmp_path / "api")


def test_a_numerical_failure_raises_the_message_cosim_run_prints(tmp_path, capsys):
    """A fixed step above the CFL limit: NumericalError naming the vessel and the time, after
    the summary (status failed, exit 1) is written."""
    data = {**TINY, "output": {"plots": False}, "numerics": {"dt": "5 ms"}}
    data["run"] = {**data["run"], "sample_interval": "5 ms"}
    sc = _scenario(tmp_path / "proj", data)
    code, printed = _cli_error(capsys, sc, "--out", tmp_path / "cli")
    assert code == 1
    with pytest.raises(NumericalError) as err:
        run_scenario(sc, tmp_path / "api")
    assert f"cosim: error: {err.value}\n" in printed
    assert "radial" in str(err.value) and "CFL" in str(err.value)
    s = json.loads((tmp_path / "api" / "summary.json").read_text())
    assert s["status"] == "failed" and s["exit_code"] == 1 and s["error"] == str(err.value)


def test_the_solver_of_a_finished_run_refuses_to_step_its_freed_fmus(tmp_path):
    """run_scenario frees the FMUs when the run ends; the solver it returns then refuses to
    step (its compiled loop holds the freed instances' pointers) with one clear error."""
    sc = _scenario(tmp_path / "proj")
    outcome = run_scenario(sc, tmp_path / "out", terminals="fmu")
    solver = outcome.result.solver
    assert outcome.status == "ok" and solver.components
    with pytest.raises(CosimError, match="FMU components were freed"):
        solver.advance(1)
