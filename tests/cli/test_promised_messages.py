"""Inputs that used to end in a traceback, a silent wait, a message without its context, or an
exit without the summary.json the README promises: each now gives one message (file, key,
value, what is allowed), its exit code, and the files it promises in --out."""

import json
import time
import zipfile

import numpy as np
import pytest

import yaml

from cosim.core import resources

from cli_helpers import REPO, TINY, summary, tiny, write_scenario

COHORT = REPO / "data" / "cohort" / "synthetic_cohort.csv"
RCR_FMU = resources.fmu_file("Cosim.Terminals.RCR")


def _option_error(capsys, *args) -> str:
    """Run cosim with a command line argparse refuses: exit 2 (argparse's SystemExit)."""
    from cosim.cli import main
    with pytest.raises(SystemExit) as exit_:
        main([str(a) for a in args])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def _refused(cli, scenario, out, *expect, option=()):
    code, err = cli("run", scenario, "--out", out, "--quiet", *option)
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.startswith("cosim: error:")]
    assert len(lines) == 1, err
    for e in expect:
        assert e in lines[0], err
    s = summary(out)
    assert s["status"] == "input_error" and s["exit_code"] == 2
    return lines[0]


def test_a_5000_deep_yaml_list(tmp_path, cli):
    sc = write_scenario(tmp_path / "p", TINY)
    sc.write_text("name: " + "[" * 5000 + "]" * 5000 + "\n")
    msg = _refused(cli, sc, tmp_path / "out", str(sc))
    assert "nest" in msg and "Recursion" not in msg


def test_a_100_deep_mapping_is_refused_before_validation(tmp_path, cli):
    sc = write_scenario(tmp_path / "p", TINY)
    sc.write_text("name: " + "{a: " * 150 + "1" + "}" * 150 + "\n")
    _refused(cli, sc, tmp_path / "out", str(sc), "nested more than 100 levels")


def test_an_fmu_whose_binary_is_not_a_shared_library(tmp_path, cli):
    proj = tmp_path / "p"
    proj.mkdir()
    with zipfile.ZipFile(RCR_FMU) as zin, zipfile.ZipFile(proj / "bad.fmu", "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename.startswith("binaries/linux64/"):
                data = b"this is not an ELF file\n" * 20
            zout.writestr(item.filename, data)
    data = tiny(outlet={"type": "component", "component": "r"})
    data["components"] = {"r": {"fmu": "bad.fmu"}}
    sc = write_scenario(proj, data)
    msg = _refused(cli, sc, tmp_path / "out", str(sc), "bad.fmu", "component 'r'",
                   "not a shared library")
    assert "cosim-fmu-run-" not in msg          # no temporary extraction folder in the message


def test_an_fmu_parameter_below_its_minimum_leaves_the_summary(tmp_path, cli):
    data = tiny(outlet={"type": "component", "component": "r"})
    data["components"] = {"r": {"fmu": "Cosim.Terminals.RCR", "parameters": {"R_p": -1.0}}}
    sc = write_scenario(tmp_path / "p", data)
    _refused(cli, sc, tmp_path / "out", str(sc), "component 'r'", "R_p", "minimum")


def test_an_option_error_leaves_the_summary(tmp_path, capsys):
    sc = write_scenario(tmp_path / "p", TINY)
    err = _option_error(capsys, "run", sc, "--out", tmp_path / "out", "--threads", "0")
    assert "--threads" in err and "at least 1" in err
    s = summary(tmp_path / "out")
    assert s["status"] == "input_error" and s["exit_code"] == 2 and "--threads" in s["error"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [".cosim-run.json",
                                                                     "summary.json"]


def test_an_option_error_keeps_an_earlier_runs_results(tmp_path, cli):
    sc = write_scenario(tmp_path / "p", TINY)
    out = tmp_path / "out"
    assert cli("run", sc, "--out", out, "--quiet")[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    err = _option_error(cli.capsys, "run", sc, "--out", out, "--terminals", "wood")
    assert "--terminals" in err and "are kept" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_an_option_error_never_writes_into_a_foreign_folder(tmp_path, capsys):
    sc = write_scenario(tmp_path / "p", TINY)
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    err = _option_error(capsys, "run", sc, "--out", out, "--threads", "x")
    assert "no summary.json" in err
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]


def test_a_three_column_inflow_table_is_refused(tmp_path, cli):
    proj = tmp_path / "p"
    sc = write_scenario(proj, TINY)
    t = np.linspace(0, 0.8, 81)
    np.savetxt(proj / "q.csv", np.column_stack([t, 2 + t, 3 + t]), delimiter=",")
    _refused(cli, sc, tmp_path / "out", str(sc), "inlet.flow.table", "q.csv", "line 1",
             "3 column(s)", "two columns")


def test_blood_rho_zero_names_file_and_key_path(tmp_path, cli):
    sc = write_scenario(tmp_path / "p", tiny(**{"blood.rho": 0}))
    _refused(cli, sc, tmp_path / "out", f"{sc}: blood.rho:", "positive")


def test_a_yaml_syntax_error_names_the_file_and_the_place(tmp_path, cli):
    sc = write_scenario(tmp_path / "p", TINY)
    sc.write_text("name: x\nvessels: [\n  - a: b\n")
    msg = _refused(cli, sc, tmp_path / "out", str(sc), "line 3, column 3")
    assert "<unicode string>" not in msg


def test_a_wrong_unit_names_the_key_path_once(tmp_path, cli):
    data = tiny()
    data["inlet"]["flow"]["unit"] = "mmHg"
    sc = write_scenario(tmp_path / "p", data)
    msg = _refused(cli, sc, tmp_path / "out", f"{sc}: inlet.flow.unit: wrong unit")
    assert msg.count("inlet.flow.unit") == 1 and "inlet.inlet" not in msg


def test_a_long_load_says_it_is_reading(tmp_path, capsys, monkeypatch):
    """A network that takes minutes to read says so every 5 s (here the real load after 5.5 s
    of waiting stands for a large file)."""
    from cosim.cli import main
    from cosim.io import loader
    real = loader.load

    def slow(*a, **kw):
        time.sleep(5.5)
        return real(*a, **kw)

    monkeypatch.setattr(loader, "load", slow)
    sc = write_scenario(tmp_path / "p", TINY)
    assert main(["run", str(sc), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert f"reading {sc} ... 5 s" in err


def test_a_large_chain_converts_each_repeated_quantity_once(tmp_path):
    """Repeated quantities are converted once (a chain of 2,000 vessels: 10,000 unit strings,
    five distinct): the load does not parse a unit per value."""
    from cosim.io import loader, schema
    n = 2000
    data = {"name": "chain", "run": {"t_end": "0.1 s"},
            "vessels": [{"name": f"v{i}", "from": f"n{i}", "to": f"n{i + 1}", "length": "1 cm",
                         "radius": "2 mm", "E": "400 kPa", "h0": "0.4 mm", "dx": "2.5 mm"}
                        for i in range(n)],
            "nodes": {"n0": {"type": "flow", "flow": "1 ml/s"},
                      f"n{n}": {"type": "resistance", "R": "1 mmHg*s/ml"}}}
    p = tmp_path / "chain.yaml"
    p.write_text(yaml.safe_dump(data))
    schema._SI.clear()
    scen = loader.load(p)
    assert len(scen.vessels) == n
    assert len([k for k in schema._SI if k[1] in ("1 cm", "2 mm", "400 kPa", "0.4 mm",
                                                     "2.5 mm")]) == 5


def test_scheduler_not_an_address_is_refused_at_once(tmp_path, cli, monkeypatch):
    import cosim.clinical.runner as runner
    monkeypatch.setattr(runner, "run_cohort", lambda *a, **k: (_ for _ in ()).throw(
        AssertionError("the cohort must not start")))
    out = tmp_path / "out"
    code, err = cli("calibrate", COHORT, "--out", out, "--scheduler", "notaurl")
    assert code == 2, err
    assert "--scheduler" in err and "notaurl" in err and "tcp://host:port" in err
    assert "missing port" not in err and "Timeout" not in err
    assert not out.exists()


def test_a_scheduler_address_of_the_documented_form_passes_the_check():
    from cosim.clinical.cli import check_scheduler
    for good in ("tcp://host:8786", "tcp://10.0.0.5:8786", "host:8786", "tls://[::1]:8786"):
        assert check_scheduler(good) == good
    for bad in ("tcp://host", "http://host:8786", "tcp://host:0", "host:port", ""):
        try:
            check_scheduler(bad)
        except ValueError as err:
            assert "--scheduler" in str(err)
        else:
            raise AssertionError(bad)


def test_an_option_error_without_out_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = _option_error(capsys, "run", "s.yaml", "--threads", "0")
    assert "--out" in err and list(tmp_path.iterdir()) == []


def test_twin_minus_one_is_refused(tmp_path, cli):
    out = tmp_path / "out"
    code, err = cli("calibrate", COHORT, "--out", out, "--twin", "-1")
    assert code == 2 and "--twin" in err and "-1" in err
    assert not out.exists()


def test_an_unknown_ssp_subject_is_refused_before_the_calibration(tmp_path, cli):
    out = tmp_path / "out"
    code, err = cli("calibrate", COHORT, "--out", out, "--subjects", "SYN01", "--ssp", "NOPE")
    assert code == 2 and "--ssp" in err and "NOPE" in err and "SYN01" in err
    assert not out.exists(), "nothing is calibrated for a refused --ssp"


def test_an_ssp_subject_left_out_by_subjects_is_refused(tmp_path, cli):
    code, err = cli("calibrate", COHORT, "--out", tmp_path / "out", "--subjects", "SYN01",
                    "--ssp", "SYN02")
    assert code == 2 and "SYN02" in err and "--subjects" in err


def test_summary_of_a_refused_option_is_json(tmp_path, capsys):
    sc = write_scenario(tmp_path / "p", TINY)
    _option_error(capsys, "run", sc, "--out", tmp_path / "out", "--no-such-option")
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert "--no-such-option" in s["error"]
