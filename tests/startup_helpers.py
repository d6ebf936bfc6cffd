"""Shared pieces of the start-up tests (tests/core, tests/cli, tests/app, tests/io): small
scenarios (cosim's format and openBF's) and a runner of fresh ``python`` processes."""

import json
import os
import subprocess
import sys
from pathlib import Path

import yaml
from tiny_scenario import TINY as TINY_BASE, write_inflow

REPO = Path(__file__).resolve().parents[1]
CCA = REPO / "scenarios" / "openbf" / "boileau2015" / "cca"

# the RCR outlet is an FMU terminal by default; plots on
TINY = {**TINY_BASE, "output": {"plots": True}}


def write_tiny(folder: Path, **output) -> Path:
    """TINY in ``folder`` (with its inflow table); ``output`` replaces keys of ``output``."""
    folder.mkdir(parents=True, exist_ok=True)
    write_inflow(folder)
    data = json.loads(json.dumps(TINY))
    data["output"].update(output)
    path = folder / "tiny.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def write_short_cca(folder: Path) -> Path:
    """openBF's cca, unchanged but for a 3 cm vessel, at most 2 cycles and a loose periodic
    criterion (an openBF file that runs in a fraction of a second)."""
    folder.mkdir(parents=True, exist_ok=True)
    data = yaml.safe_load((CCA / "cca.yaml").read_text())
    data["network"][0]["L"] = 30.0e-3
    data["solver"]["cycles"] = 2
    data["solver"]["convergence_tolerance"] = 100.0    # mmHg: periodic after 2 cycles
    (folder / "cca_inlet.dat").write_bytes((CCA / "cca_inlet.dat").read_bytes())
    path = folder / "cca.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def python(code: str, *, env: dict | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -c code`` in a fresh process (the environment plus ``env``); checked."""
    full = {**os.environ, **(env or {})}
    for k, v in (env or {}).items():
        if v is None:
            full.pop(k)
    proc = subprocess.run([sys.executable, "-c", code], env=full, capture_output=True,
                          text=True, stdin=subprocess.DEVNULL, timeout=timeout, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


HEAVY = ("numpy", "numba", "scipy", "matplotlib", "pint", "pydantic", "fmpy", "casadi", "dask",
         "lxml")
"""Libraries that cost tenths of a second each to import."""


def loaded(modules) -> str:
    """Python code printing, as JSON, which of ``modules`` are in sys.modules."""
    return f"import json, sys; print(json.dumps([m for m in {list(modules)!r} if m in sys.modules]))"
