"""Compile an FMU's C sources with the system C compiler and zip the FMU reproducibly.

Reproducibility: the compiler runs in a fresh temporary directory on relative paths,
without debug information; zip entries are sorted, dated 1980-01-01 and stored with fixed
permissions, so the same sources and tools give byte-identical FMUs.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from .errors import BuildError

PLATFORM = {"2.0": "linux64", "3.0": "x86_64-linux"}
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall",
          "-Wno-unused-function", "-Wno-unused-variable"]


@dataclass(frozen=True)
class Target:
    """A platform the FMUs ship a binary for, and the C compiler that builds it."""
    name: str                 # FMI 3.0 platform tuple
    fmi2_folder: str          # binaries/<folder> of FMI 2.0 (aarch64-linux: FMI 2.0.4 allows the tuple)
    cc: str
    ext: str
    flags: tuple[str, ...]


TARGETS = (
    Target("x86_64-linux", "linux64", "", ".so", tuple(CFLAGS)),
    # MinGW-w64: only KERNEL32 and msvcrt (libgcc linked statically), no time stamp (reproducible)
    Target("x86_64-windows", "win64", "x86_64-w64-mingw32-gcc", ".dll",
           ("-std=c99", "-O2", "-shared", "-s", "-static-libgcc", "-Wl,--no-insert-timestamp", "-Wall",
            "-Wno-unused-function", "-Wno-unused-variable")),
    Target("aarch64-linux", "aarch64-linux", "aarch64-linux-gnu-gcc", ".so", tuple(CFLAGS)),
)


def target_compiler(target: Target) -> str:
    cc = target.cc or compiler()
    if not shutil.which(cc):
        raise BuildError(f"no C compiler {cc} for the platform {target.name} (the set-up, "
                         "`make setup`, installs it with apt-get)")
    return cc


def target_folder(target: Target, fmi_version: str) -> str:
    return target.fmi2_folder if fmi_version == "2.0" else target.name


def target_compiler_version(target: Target) -> str:
    out = subprocess.run([target_compiler(target), "--version"], capture_output=True, text=True)
    return out.stdout.splitlines()[0].strip() if out.returncode == 0 else "unknown"
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def compiler() -> str:
    """The C compiler: ``$CC`` or ``cc``/``gcc`` on PATH."""
    for cand in (os.environ.get("CC"), "cc", "gcc"):
        if cand and shutil.which(cand):
            return cand
    raise BuildError("no C compiler found (set CC or install gcc)")


def compiler_version() -> str:
    out = subprocess.run([compiler(), "--version"], capture_output=True, text=True)
    return out.stdout.splitlines()[0].strip() if out.returncode == 0 else "unknown"


def compile_shared(sources_dir: Path, c_files: list[str], identifier: str, model: str,
                   target: Target = TARGETS[0]) -> bytes:
    """Compile ``c_files`` (in ``sources_dir``) into a shared library for ``target``; return
    its bytes."""
    with tempfile.TemporaryDirectory(prefix="cosim-cc-") as tmp:
        src = Path(tmp) / "sources"
        shutil.copytree(sources_dir, src)
        out = f"{identifier}{target.ext}"
        cmd = [target_compiler(target), *target.flags, "-I", "sources", "-o", out,
               *[f"sources/{f}" for f in c_files], "-lm"]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"{model}: the C compiler failed:\n{' '.join(cmd)}\n{proc.stderr}")
        return (Path(tmp) / out).read_bytes()


def write_fmu(path: Path, files: dict[str, bytes]) -> None:
    """Write a zip archive with the given {archive name: content}, reproducibly."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".part")
    with zipfile.ZipFile(tmp, "w") as zf:
        for name in sorted(files):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o644 & 0xFFFF) << 16
            info.create_system = 3  # unix
            zf.writestr(info, files[name], compress_type=zipfile.ZIP_DEFLATED, compresslevel=9)
    tmp.replace(path)
