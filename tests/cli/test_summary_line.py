"""``cosim run`` prints its summary line (how the run ended, the result's warnings) once the data
files are in place, before ``waveforms.png`` is drawn; the count of files written comes last."""

import cosim.io.results
from cosim.cli import main

from startup_helpers import write_tiny


def test_the_summary_line_is_printed_before_the_plot_is_drawn(tmp_path, capsys, monkeypatch):
    scenario = write_tiny(tmp_path / "proj")
    out = tmp_path / "out"
    drawn = cosim.io.results.plot_waveforms
    seen = {}

    def plot(result, path):
        seen["before"] = capsys.readouterr().err
        seen["files"] = sorted(p.name for p in out.iterdir())
        drawn(result, path)

    monkeypatch.setattr(cosim.io.results, "plot_waveforms", plot)
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    after = capsys.readouterr().err
    last = seen["before"].rstrip("\n").splitlines()[-1]
    assert "; wall time " in last                                 # the summary line
    assert "summary.json" in seen["files"] and "radial_P.csv" in seen["files"]
    assert after == f"wrote 8 files to {out}/\n"                 # 7 data files + the plot
    assert (out / "waveforms.png").is_file()


def test_a_plot_that_fails_leaves_the_run_and_its_files_standing(tmp_path, capsys, monkeypatch):
    """A drawing error (or a full disk while the PNG is written) after the data files are
    committed: exit 0, the data files and summary.json kept, summary.json says why there is no
    plot (``plot_error``), one warning line, no partial waveforms.png."""
    import json
    from cosim.io.output_folder import TMP_PREFIX
    scenario = write_tiny(tmp_path / "proj")
    out = tmp_path / "out"

    def plot(result, path):
        path.write_bytes(b"\x89PNG half")
        raise ValueError("no backend")

    monkeypatch.setattr(cosim.io.results, "plot_waveforms", plot)
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "cosim: warning: waveforms.png not drawn: ValueError: no backend" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["exit_code"] == 0
    assert summary["plot_error"] == "waveforms.png not drawn: ValueError: no backend"
    names = sorted(p.name for p in out.iterdir())
    assert "waveforms.png" not in names and "radial_P.csv" in names
    assert not [n for n in names if n.startswith(TMP_PREFIX)], names     # no temporary left
