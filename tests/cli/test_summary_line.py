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
