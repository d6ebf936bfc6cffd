"""An FMU refuses pointers it has freed: after FreeInstance every call on the instance returns
Error, and after FreeFMUState the state is refused, also under an allocator that never reuses
memory (tests/lumped/data/drivers/after_free.c brings its own malloc/free for the whole
process, so a freed block keeps what the FMU left in it: the magic fields must have been
cleared, stores that gcc -O2 removes as dead before free() unless they are volatile)."""
from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

DRIVERS = Path(__file__).parent / "data" / "drivers"
RCR = "Cosim.Terminals.RCR"


@pytest.mark.parametrize("version", ("2.0", "3.0"))
def test_calls_with_freed_pointers_are_errors(fmu_path, version, tmp_path):
    cc = shutil.which("cc") or shutil.which("gcc")
    fmu = fmu_path(RCR, version)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    exe = tmp_path / "after_free"
    build = subprocess.run(
        [cc, "-std=c11", "-O2", "-Wall", "-rdynamic", f"-DFMI{version[0]}",
         "-I", str(tmp_path / "sources"), str(DRIVERS / "after_free.c"), "-o", str(exe), "-ldl"],
        capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    folder = "linux64" if version == "2.0" else "x86_64-linux"
    binary = tmp_path / "binaries" / folder / "Cosim_Terminals_RCR.so"
    token = md.guid if version == "2.0" else md.instantiationToken
    run = subprocess.run([str(exe), str(binary), token, str(vr["Q_in"]), str(vr["P_in"])],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and run.stdout.strip().endswith("OK"), run.stdout + run.stderr


@pytest.mark.parametrize("version", ("2.0", "3.0"))
def test_the_shipped_linux_binaries_refuse_freed_pointers(version, tmp_path):
    """The same driver on the shipped fmus/ binaries: x86_64-linux natively and aarch64-linux
    under qemu-user. (The Windows DLL is built from the same C with the same volatile stores;
    its allocator cannot be replaced this way, so it is not run here.)"""
    from cosim.core.resources import fmu_file
    fmu = fmu_file(RCR, version)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    token = md.guid if version == "2.0" else md.instantiationToken
    args = [token, str(vr["Q_in"]), str(vr["P_in"])]
    folders = {"2.0": ("linux64", "aarch64-linux"), "3.0": ("x86_64-linux", "aarch64-linux")}
    for folder, cc, runner in ((folders[version][0], shutil.which("cc") or "gcc", []),
                               (folders[version][1], shutil.which("aarch64-linux-gnu-gcc"),
                                [shutil.which("qemu-aarch64"), "-L", "/usr/aarch64-linux-gnu"])):
        if cc is None or None in runner:
            pytest.fail("aarch64-linux-gnu-gcc or qemu-aarch64 is missing: the set-up "
                        "(`make setup`) installs them with apt-get")
        exe = tmp_path / f"after_free_{folder}"
        build = subprocess.run(
            [cc, "-std=c11", "-O2", "-Wall", "-rdynamic", f"-DFMI{version[0]}",
             "-I", str(tmp_path / "sources"), str(DRIVERS / "after_free.c"), "-o", str(exe),
             "-ldl"], capture_output=True, text=True)
        assert build.returncode == 0, build.stderr
        binary = tmp_path / "binaries" / folder / "Cosim_Terminals_RCR.so"
        run = subprocess.run([*runner, str(exe), str(binary), *args], capture_output=True,
                             text=True, timeout=300)
        assert run.returncode == 0 and run.stdout.strip().endswith("OK"), \
            folder + "\n" + run.stdout + run.stderr
