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
from pathlib import Path

from .errors import BuildError

PLATFORM = {"2.0": "linux64", "3.0": "x86_64-linux"}
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall",
          "-Wno-unused-function", "-Wno-unused-variable"]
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


def compile_shared(sources_dir: Path, c_files: list[str], identifier: str, model: str) -> bytes:
    """Compile ``c_files`` (in ``sources_dir``) into a shared library; return its bytes."""
    with tempfile.TemporaryDirectory(prefix="cosim-cc-") as tmp:
        src = Path(tmp) / "sources"
        shutil.copytree(sources_dir, src)
        cmd = [compiler(), *CFLAGS, "-I", "sources", "-o", f"{identifier}.so",
               *[f"sources/{f}" for f in c_files], "-lm"]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"{model}: the C compiler failed:\n{' '.join(cmd)}\n{proc.stderr}")
        return (Path(tmp) / f"{identifier}.so").read_bytes()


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
