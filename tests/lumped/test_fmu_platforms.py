"""The shipped FMUs carry binaries for x86_64-linux, x86_64-windows and aarch64-linux: each
depends on system libraries only (x86_64-linux: no glibc symbol above 2.17); the Windows
DLL runs under wine and the aarch64 library under qemu-user with results identical bit for
bit to the native ones (the stiff RCR, FMI 2.0 and 3.0, tests/lumped/data/drivers/load_fmi*.c);
a state serialized on Linux restores on Windows and on aarch64."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from cosim.core import resources
from cosim.core.resources import fmu_file
from cosim.lumped.build import MODELS

DRIVERS = Path(__file__).parent / "data" / "drivers"
FOLDERS = {"2.0": ("linux64", "win64", "aarch64-linux"),
           "3.0": ("x86_64-linux", "x86_64-windows", "aarch64-linux")}


def _binary(tmp: Path, model: str, version: str, folder: str) -> Path:
    ident = model.replace(".", "_")
    ext = ".dll" if "win" in folder else ".so"
    out = tmp / folder / f"{ident}{ext}"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(zipfile.ZipFile(fmu_file(model, version)).read(f"binaries/{folder}/{ident}{ext}"))
    return out


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is missing: the set-up (`make setup`) installs it with apt-get")
    return path


@pytest.mark.parametrize("version", ("2.0", "3.0"))
@pytest.mark.parametrize("model", MODELS)
def test_binaries_need_only_system_libraries(tmp_path, model, version):
    linux, win, arm = (_binary(tmp_path, model, version, f) for f in FOLDERS[version])
    glibc = re.findall(r"GLIBC_(\d+)\.(\d+)", subprocess.run(
        ["objdump", "-T", str(linux)], capture_output=True, text=True, check=True).stdout)
    assert glibc and max((int(a), int(b)) for a, b in glibc) <= (2, 17)
    needed = re.findall(r"NEEDED.*\[(.*)\]", subprocess.run(
        ["readelf", "-d", str(linux)], capture_output=True, text=True, check=True).stdout)
    assert set(needed) <= {"libc.so.6", "libm.so.6"}
    pe = subprocess.run([_tool("x86_64-w64-mingw32-objdump"), "-p", str(win)],
                        capture_output=True, text=True, check=True).stdout
    assert {d.lower() for d in re.findall(r"DLL Name: (\S+)", pe)} <= {"kernel32.dll",
                                                                      "msvcrt.dll"}
    exports = re.findall(r"^\s+\[\s*\d+\] (\w+)", pe, flags=re.M)
    assert exports and all(e.startswith(f"fmi{version[0]}") for e in exports)
    elf = subprocess.run([_tool("aarch64-linux-gnu-readelf"), "-h", "-d", "--dyn-syms", str(arm)],
                         capture_output=True, text=True, check=True).stdout
    assert "AArch64" in elf
    assert set(re.findall(r"NEEDED.*\[(.*)\]", elf)) <= {"libc.so.6", "libm.so.6"}


def test_manifest_records_every_binary_with_checksum_and_toolchain():
    import hashlib

    manifest = json.loads((resources.fmus() / "manifest.json").read_text())
    for e in manifest["fmus"]:
        if e["route"] == "openmodelica":
            continue
        assert e["platforms"] == sorted(FOLDERS[e["fmi_version"]], key=e["platforms"].index)
        assert set(e["platforms"]) == set(FOLDERS[e["fmi_version"]])
        z = zipfile.ZipFile(resources.fmus() / e["file"])
        for b in e["binaries"]:
            assert hashlib.sha256(z.read(b["file"])).hexdigest() == b["sha256"]
            assert b["toolchain"]


def _run(cmd, **kw):
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    assert proc.returncode == 0 and proc.stdout.strip().endswith("OK"), proc.stdout + proc.stderr
    return [line for line in proc.stdout.splitlines() if re.fullmatch(r"[0-9a-f]{16}", line)]


@pytest.fixture(scope="module")
def wine_prefix(tmp_path_factory):
    """One wine prefix for the module (creating one takes about 15 s)."""
    return tmp_path_factory.mktemp("wine")


@pytest.mark.parametrize("version", ("2.0", "3.0"))
def test_windows_and_aarch64_binaries_run_identically_and_restore_a_linux_state(
        tmp_path, wine_prefix, version):
    model = "Cosim.Terminals.RCR"
    guid = read_model_description(str(fmu_file(model, version))).guid
    linux, win, arm = (_binary(tmp_path, model, version, f) for f in FOLDERS[version])
    with zipfile.ZipFile(fmu_file(model, version)) as z:
        z.extractall(tmp_path / "fmu")
    include = ["-I", str(tmp_path / "fmu" / "sources")]
    src = str(DRIVERS / f"load_fmi{version[0]}.c")
    native = tmp_path / "load"
    subprocess.run([shutil.which("cc") or "gcc", "-std=c99", *include, src, "-o", str(native),
                    "-ldl", "-lm"], check=True)
    ref = _run([str(native), str(linux), guid])
    state = tmp_path / "state.bin"
    first = _run([str(native), str(linux), guid, "save", str(state)])
    assert len(ref) == 200 and first == ref[:100]
    # Windows, under wine
    exe = tmp_path / "load.exe"
    subprocess.run([_tool("x86_64-w64-mingw32-gcc"), "-std=c99", "-O1", *include, src, "-o",
                    str(exe), "-static-libgcc"], check=True)
    wine = shutil.which("wine64") or shutil.which("wine") or "/usr/lib/wine/wine64"
    if not Path(wine).exists():
        pytest.fail("wine is missing: the set-up (`make setup`) installs wine64 with apt-get")
    env = {"WINEPREFIX": str(wine_prefix), "WINEDEBUG": "-all", "HOME": str(tmp_path),
           "PATH": "/usr/bin:/bin"}
    assert _run([wine, str(exe), str(win), guid], env=env) == ref
    assert _run([wine, str(exe), str(win), guid, "load", "Z:" + str(state)], env=env) == ref[100:]
    # aarch64, under qemu-user
    arm_exe = tmp_path / "load.arm"
    subprocess.run([_tool("aarch64-linux-gnu-gcc"), "-std=c99", *include, src, "-o",
                    str(arm_exe), "-ldl", "-lm"], check=True)
    qemu = [_tool("qemu-aarch64"), "-L", "/usr/aarch64-linux-gnu"]
    assert _run([*qemu, str(arm_exe), str(arm), guid]) == ref
    assert _run([*qemu, str(arm_exe), str(arm), guid, "load", str(state)]) == ref[100:]


def test_fmpy_builds_a_binary_from_the_sources_given_an_absolute_path(tmp_path):
    """fmpy's CMake build of the sources: "No SOURCES given to target" with a relative
    directory (fmpy 0.3.32), works with an absolute one; the result runs."""
    from fmpy.build import build_platform_binary
    from fmpy.fmi3 import FMU3Slave

    path = fmu_file("Cosim.Terminals.Resistance", "3.0")
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(path) as z:
        z.extractall(unzip)
    shutil.rmtree(unzip / "binaries")
    build_platform_binary(str(unzip.resolve()))
    md = read_model_description(str(path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(unzip),
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate(logMessage=lambda *a: None)
    fmu.enterInitializationMode(startTime=0.0)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setFloat64([vr["Q_in"]], [2e-6])
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-3)
    assert fmu.getFloat64([vr["P_in"]]) == [200.0]  # R = 1e8 Pa.s/m3
    fmu.terminate()
    fmu.freeInstance()
