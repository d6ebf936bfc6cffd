"""The plot of a run: drawn after the data files are in place, skippable (``--no-plots``,
``output.plots: false``), and documented."""

import json
import os

import pytest

import cosim.io.results
from cosim.io import loader
from cosim.cli import main
from cosim.io.output_folder import MANIFEST, OutputFolder, fingerprint
from cosim.io.results import write_result
from cosim.solve.run_loop import run

from startup_helpers import REPO, write_tiny

DATA = {"radial_P.csv", "radial_Q.csv", "radial_A.csv", "radial_u.csv", "probe_mid.csv",
        "summary.json"}


def _manifest(out) -> dict:
    return json.loads((out / MANIFEST).read_text())["files"]


def _cosim(*args) -> int:
    return main([str(a) for a in args])


def test_no_plots_writes_the_data_files_only_and_removes_an_earlier_plot(tmp_path):
    scenario = write_tiny(tmp_path / "proj")
    out = tmp_path / "out"
    assert _cosim("run", scenario, "--out", out, "--quiet") == 0
    assert (out / "waveforms.png").is_file() and "waveforms.png" in _manifest(out)
    assert _manifest(out)["waveforms.png"] == fingerprint(out / "waveforms.png")
    assert _cosim("run", scenario, "--out", out, "--quiet", "--no-plots") == 0
    names = set(os.listdir(out))
    assert DATA <= names and "waveforms.png" not in names    # the folder holds one run's files
    assert "waveforms.png" not in _manifest(out) and DATA <= set(_manifest(out))


def test_output_plots_false_in_the_scenario_skips_the_plot(tmp_path):
    scenario = write_tiny(tmp_path / "proj", plots=False)
    out = tmp_path / "out"
    assert _cosim("run", scenario, "--out", out, "--quiet") == 0
    assert DATA <= set(os.listdir(out)) and not (out / "waveforms.png").exists()


@pytest.fixture(scope="module")
def tiny_result(tmp_path_factory):
    scen = loader.load(write_tiny(tmp_path_factory.mktemp("proj")))
    result = run(scen.solver(terminals="native"), probes=scen.probes(), stop=scen.stop,
                 sample_interval=scen.sample_interval, period=scen.period)
    assert result.status == "ok"
    return result


def test_the_plot_is_drawn_after_the_data_files_and_a_stop_while_plotting_keeps_them(
        tmp_path, tiny_result, monkeypatch):
    out = tmp_path / "out"
    seen = {}

    def stopped_while_plotting(result, path):
        seen["files"] = set(os.listdir(out))
        seen["manifest"] = set(_manifest(out))
        path.write_bytes(b"half a png")
        raise KeyboardInterrupt        # Ctrl-C, a kill or a crash in matplotlib

    monkeypatch.setattr(cosim.io.results, "plot_waveforms", stopped_while_plotting)
    with pytest.raises(KeyboardInterrupt):
        write_result(tiny_result, OutputFolder.prepare(out))
    assert DATA <= seen["files"] and DATA <= seen["manifest"]      # in place before the plot
    names = set(os.listdir(out))
    assert names == DATA | {MANIFEST}                 # no plot, no temporary file left
    manifest = _manifest(out)
    assert set(manifest) == DATA and all(fingerprint(out / n) == manifest[n] for n in DATA)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"


def test_a_plot_is_added_to_the_data_files_of_the_same_run(tmp_path, tiny_result):
    out = tmp_path / "out"
    written = write_result(tiny_result, OutputFolder.prepare(out))
    assert {p.name for p in written} == DATA | {"waveforms.png"}
    assert (out / "waveforms.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(_manifest(out)) == DATA | {"waveforms.png"}


def test_no_plots_is_documented(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    assert "--no-plots" in capsys.readouterr().out
    assert "--no-plots" in (REPO / "README.md").read_text()
    fmt = (REPO / "docs" / "scenario-format.md").read_text()
    assert "--no-plots" in fmt and "plots: false" in fmt
