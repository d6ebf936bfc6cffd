"""A terminal that goes away mid-run (``cosim run ... 2>&1 | head -1``) costs the run nothing:
the lines printed after it are dropped, the run ends with its own exit code and every file."""

import json
import os
import subprocess
import sys
from pathlib import Path

from startup_helpers import write_tiny


def test_a_closed_stderr_neither_kills_the_run_nor_loses_its_files(tmp_path):
    scenario = write_tiny(tmp_path / "proj")
    out = tmp_path / "out"
    exe = Path(sys.executable).parent / "cosim"        # the console script of the venv
    assert exe.is_file(), "the cosim console script is not installed next to python"
    proc = subprocess.Popen([str(exe), "run", str(scenario), "--out", str(out)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    first = proc.stderr.readline()      # what `head -1` reads, before it exits
    proc.stderr.close()
    code = proc.wait(timeout=600)
    assert first.startswith("cosim "), first
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["exit_code"] == 0
    listed = json.loads((out / ".cosim-run.json").read_text())
    names = listed["files"] if isinstance(listed, dict) else listed
    assert "waveforms.png" in {Path(n).name for n in names}
    assert all((out / Path(n).name).is_file() for n in names)
    assert not [p for p in os.listdir(out) if p.endswith(".tmp") or p.startswith(".tmp")]
