"""Fuzz test: every shipped FMU (fmus/, FMI 2.0 and 3.0) is compiled from its sources with
the address and undefined-behaviour sanitizers into the fuzz drivers of
tests/lumped/data/drivers (fuzz_fmi2.c, fuzz_fmi3.c), which make random FMI calls: value
references including 0, 0x7FFFFFFF, 0x80000000 and 0xFFFFFFFF, calls in wrong states, NULL,
foreign and misaligned instance and state pointers, non-finite and out-of-bounds values,
forged serialized states. Any sanitizer report, any OK status for an invalid call and any
OK get with a non-finite value fails the test; the drivers also report how many calls of
each function succeeded, so a fuzzer stuck before initialization would fail too."""
from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from cosim.core.resources import fmu_file
from cosim.lumped.build import MODELS

DRIVERS = Path(__file__).parent / "data" / "drivers"
SEEDS = (1, 2)
CALLS = 30000
#: functions that must have succeeded at least once per run (the fuzzer got that far)
MUST_SUCCEED = {
    "2.0": ("fmi2ExitInitializationMode", "fmi2DoStep", "fmi2GetReal", "fmi2SetReal",
            "fmi2GetDirectionalDerivative", "fmi2SetFMUstate", "fmi2SerializeFMUstate",
            "fmi2DeSerializeFMUstate", "fmi2GetDerivatives", "fmi2EnterContinuousTimeMode"),
    "3.0": ("fmi3ExitInitializationMode", "fmi3DoStep", "fmi3GetFloat64", "fmi3SetFloat64",
            "fmi3GetDirectionalDerivative", "fmi3SetFMUState", "fmi3SerializeFMUState",
            "fmi3DeserializeFMUState", "fmi3GetContinuousStateDerivatives",
            "fmi3EnterContinuousTimeMode"),
}


def source_files(fmu: Path, version: str, dest: Path) -> list[Path]:
    """Extract the FMU into ``dest``; the C files it lists for compilation."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
        if version == "2.0":
            root = ET.fromstring(z.read("modelDescription.xml"))
            names = [f.attrib["name"] for f in root.find("CoSimulation/SourceFiles")]
        else:
            build = ET.fromstring(z.read("sources/buildDescription.xml"))
            names = [f.attrib["name"] for f in build.iter("SourceFile")]
    return [dest / "sources" / n for n in names]


@pytest.mark.parametrize("version", ("2.0", "3.0"))
@pytest.mark.parametrize("model", MODELS)
def test_fuzzed_fmi_calls_are_safe_and_honest(tmp_path, model, version):
    cc = shutil.which("cc") or shutil.which("gcc")
    files = source_files(fmu_file(model, version), version, tmp_path)
    exe = tmp_path / "fuzz"
    build = subprocess.run(
        [cc, "-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
         "-I", str(tmp_path / "sources"), *map(str, files),
         str(DRIVERS / f"fuzz_fmi{version[0]}.c"), "-o", str(exe), "-lm"],
        capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    for seed in SEEDS:
        run = subprocess.run([str(exe), str(seed), str(CALLS)], capture_output=True, text=True,
                             timeout=300)
        report = run.stdout + run.stderr
        assert run.returncode == 0 and run.stdout.strip().endswith("OK"), report[-4000:]
        assert "runtime error" not in report and "Sanitizer" not in report, report[-4000:]
        succeeded = {}
        for name, count in re.findall(r"^(\w+): (\d+) OK$", run.stdout, flags=re.M):
            succeeded[name] = succeeded.get(name, 0) + int(count)
        for name in MUST_SUCCEED[version]:
            assert succeeded.get(name, 0) > 0, f"seed {seed}: {name} never succeeded\n{run.stdout}"
