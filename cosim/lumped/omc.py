"""OpenModelica route: when ``omc`` is on PATH, also export FMI 2.0 FMUs with OpenModelica.

OpenModelica cannot be installed on the reference machine (see docs/organ-models.md), so the
FMUs that cosim itself uses and tests are always the ones of the rumoca/CasADi route. With
``omc`` available, ``cosim build-fmus`` additionally writes ``omc/fmi2/<id>.fmu`` exported
by OpenModelica from the same ``.mo`` sources and lists them in the manifest, as an
independent export by a Modelica tool. Set ``COSIM_USE_OMC=0`` to skip it.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from .errors import BuildError


def find_omc() -> str | None:
    """Path of ``omc`` unless ``COSIM_USE_OMC=0``."""
    if os.environ.get("COSIM_USE_OMC", "1") == "0":
        return None
    return shutil.which("omc")


def omc_version(omc: str) -> str:
    proc = subprocess.run([omc, "--version"], capture_output=True, text=True, timeout=60)
    return (proc.stdout or proc.stderr).strip().splitlines()[0] if proc.returncode == 0 else "unknown"


def script(package_mo: Path, class_name: str, prefix: str) -> str:
    """The OpenModelica script exporting ``class_name`` as an FMI 2.0 ME+CS FMU."""
    return "\n".join([
        f'loadFile("{package_mo.as_posix()}"); getErrorString();',
        f'buildModelFMU({class_name}, version="2.0", fmuType="me_cs", '
        f'fileNamePrefix="{prefix}"); getErrorString();',
        "",
    ])


def export_fmi2(omc: str, mo_root: Path, class_name: str, out_dir: Path) -> Path:
    """Export one FMU with OpenModelica into ``out_dir/omc/fmi2``; return its path."""
    prefix = class_name.replace(".", "_")
    package_mo = (mo_root / class_name.split(".")[0] / "package.mo").resolve()
    with tempfile.TemporaryDirectory(prefix="cosim-omc-") as tmp:
        mos = Path(tmp) / "export.mos"
        mos.write_text(script(package_mo, class_name, prefix))
        proc = subprocess.run([omc, str(mos)], cwd=tmp, capture_output=True, text=True,
                              timeout=600)
        produced = Path(tmp) / f"{prefix}.fmu"
        if proc.returncode != 0 or not produced.is_file():
            raise BuildError(f"{class_name}: OpenModelica could not export the FMU:\n"
                             f"{proc.stdout}\n{proc.stderr}")
        dest = out_dir / "omc" / "fmi2" / f"{prefix}.fmu"
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(produced, dest)
    return dest
