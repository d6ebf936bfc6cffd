"""The ``cosim`` command ends a run's process without the interpreter's teardown: the exit
code, the files, the terminal output and the clean-up of the FMUs' extracted files are those of
a normal exit."""

import json
import os
import subprocess
import sys
from pathlib import Path

from startup_helpers import write_tiny


def _cosim(tmp_path: Path, *args) -> subprocess.CompletedProcess:
    tmp = tmp_path / "tmpdir"                  # the FMUs' extracted files would stay here
    tmp.mkdir(exist_ok=True)
    exe = Path(sys.executable).parent / "cosim"        # the console script of the venv
    assert exe.is_file(), "the cosim console script is not installed next to python"
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, timeout=600,
                          env={**os.environ, "TMPDIR": str(tmp)})


def test_a_run_through_the_console_script_exits_cleanly(tmp_path):
    scenario = write_tiny(tmp_path / "proj")
    out = tmp_path / "out"
    proc = _cosim(tmp_path, "run", scenario, "--out", out, "--no-plots")
    assert proc.returncode == 0, proc.stderr
    assert "wrote 7 files" in proc.stderr and proc.stderr.endswith(f"{out}/\n")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["terminals"] == "fmu"
    assert os.listdir(tmp_path / "tmpdir") == []       # the FMU's extracted files are gone


def test_an_input_error_keeps_its_exit_code_and_message(tmp_path):
    scenario = write_tiny(tmp_path / "proj", plots="maybe")
    proc = _cosim(tmp_path, "run", scenario, "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert "output.plots" in proc.stderr and "Traceback" not in proc.stderr
