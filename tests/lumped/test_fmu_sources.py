"""The FMUs are source FMUs: their sources/ folder alone compiles (here with the address
and undefined-behaviour sanitizers) into a program that drives the FMI functions through a
normal run and through wrong calls, without any memory error and with the expected status
codes (tests/lumped/data/drivers)."""
from __future__ import annotations

import shutil
import subprocess
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

DRIVERS = Path(__file__).parent / "data" / "drivers"
CASES = [("Cosim.Terminals.RCR", "2.0"), ("Cosim.Organs.Liver", "2.0"),
         ("Cosim.Terminals.Resistance", "2.0"), ("Cosim.Organs.Liver", "3.0"),
         ("Cosim.Terminals.RCRPressureInput", "3.0")]


def _sources(fmu: Path, version: str, dest: Path) -> list[str]:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
        if version == "2.0":
            root = ET.fromstring(z.read("modelDescription.xml"))
            return [f.attrib["name"] for f in root.find("CoSimulation/SourceFiles")]
        build = ET.fromstring(z.read("sources/buildDescription.xml"))
        return [f.attrib["name"] for f in build.iter("SourceFile")]


@pytest.mark.parametrize("model,version", CASES)
def test_sources_compile_and_run_clean_under_sanitizers(fmu_path, tmp_path, model, version):
    cc = shutil.which("cc") or shutil.which("gcc")
    files = _sources(fmu_path(model, version), version, tmp_path)
    driver = DRIVERS / f"driver_fmi{version[0]}.c"
    exe = tmp_path / "driver"
    cmd = [cc, "-std=c99", "-g", "-O1", "-fsanitize=address,undefined",
           "-fno-sanitize-recover=all", "-I", str(tmp_path / "sources"),
           *[str(tmp_path / "sources" / f) for f in files], str(driver), "-o", str(exe), "-lm"]
    build = subprocess.run(cmd, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and run.stdout.strip().endswith("OK"), run.stdout + run.stderr
