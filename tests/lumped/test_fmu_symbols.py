"""Symbols: two FMUs never share a C symbol. The shipped binaries export only the FMI
functions; two source FMUs compiled with FMI2_FUNCTION_PREFIX link into one program; two
binaries compiled without hidden visibility (the manual compile line of
docs/organ-models.md without -fvisibility=hidden) loaded with RTLD_GLOBAL into one process
each run their own model."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from cosim.core.resources import fmu_file
from cosim.lumped.build import MODELS
from tests.lumped.test_fmu_fuzz import source_files

DRIVERS = Path(__file__).parent / "data" / "drivers"
RCR, RES = "Cosim.Terminals.RCR", "Cosim.Terminals.Resistance"
Q_IN = 2e-6
#: Resistance defaults R = 1e8, P_out = 0; RCR defaults R_p = 1e7, P_C(0) = 0, after 1 ms
P_RES = 1e8 * Q_IN


def _cc() -> str:
    return shutil.which("cc") or shutil.which("gcc")


@pytest.mark.parametrize("version", ("2.0", "3.0"))
@pytest.mark.parametrize("model", MODELS)
def test_shipped_linux_binary_exports_only_fmi_functions(tmp_path, model, version):
    fmu = fmu_file(model, version)
    ident = model.replace(".", "_")
    platform = "linux64" if version == "2.0" else "x86_64-linux"
    so = tmp_path / "lib.so"
    so.write_bytes(zipfile.ZipFile(fmu).read(f"binaries/{platform}/{ident}.so"))
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True,
                         check=True).stdout
    names = [line.split()[-1] for line in out.splitlines() if line.strip()]
    prefix = f"fmi{version[0]}"
    assert names and all(n.startswith(prefix) for n in names), \
        [n for n in names if not n.startswith(prefix)]


def test_two_source_fmus_link_into_one_program(tmp_path):
    cc, objects = _cc(), []
    guids = []
    for model in (RCR, RES):
        ident = model.replace(".", "_")
        d = tmp_path / ident
        files = source_files(fmu_file(model, "2.0"), "2.0", d)
        guids.append(read_model_description(str(fmu_file(model, "2.0"))).guid)
        for f in files:
            obj = d / (f.stem + ".o")
            subprocess.run([cc, "-std=c99", "-O1", "-c", f"-DFMI2_FUNCTION_PREFIX={ident}_",
                            "-I", str(d / "sources"), str(f), "-o", str(obj)], check=True)
            objects.append(str(obj))
    exe = tmp_path / "two"
    link = subprocess.run([cc, "-std=c99", "-I", str(tmp_path / "Cosim_Terminals_RCR" / "sources"),
                           str(DRIVERS / "two_fmus_fmi2.c"), *objects, "-o", str(exe), "-lm"],
                          capture_output=True, text=True)
    assert link.returncode == 0, link.stderr  # no duplicate definitions
    run = subprocess.run([str(exe), *guids], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    p_rcr, p_res = map(float, run.stdout.split()[-2:])
    assert p_res == P_RES
    assert p_rcr > 1e7 * Q_IN  # R_p Q_in plus the capacitor's charge after one step


_RTLD_SCRIPT = textwrap.dedent("""
    import ctypes, sys
    libs = [ctypes.CDLL(p, mode=ctypes.RTLD_GLOBAL) for p in sys.argv[1:3]]
    guid = sys.argv[3].encode()

    class Callbacks(ctypes.Structure):
        _fields_ = [("logger", ctypes.c_void_p), ("allocate", ctypes.c_void_p),
                    ("free", ctypes.c_void_p), ("step_finished", ctypes.c_void_p),
                    ("env", ctypes.c_void_p)]

    res = libs[1]  # the Resistance FMU, loaded after the RCR FMU
    res.fmi2Instantiate.restype = ctypes.c_void_p
    res.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                    ctypes.c_char_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
    for f in ("fmi2SetupExperiment", "fmi2EnterInitializationMode",
              "fmi2ExitInitializationMode", "fmi2SetReal", "fmi2GetReal", "fmi2FreeInstance"):
        getattr(res, f).argtypes = None
    cb = Callbacks()
    c = ctypes.c_void_p(res.fmi2Instantiate(b"r", 1, guid, b"", ctypes.byref(cb), 0, 0))
    vr_q, vr_p = (ctypes.c_uint * 1)(3), (ctypes.c_uint * 1)(4)
    q, p = (ctypes.c_double * 1)(%r), (ctypes.c_double * 1)(-1.0)
    st = [res.fmi2SetupExperiment(c, 0, ctypes.c_double(0), ctypes.c_double(0), 0,
                                  ctypes.c_double(0)),
          res.fmi2EnterInitializationMode(c), res.fmi2SetReal(c, vr_q, ctypes.c_size_t(1), q),
          res.fmi2ExitInitializationMode(c), res.fmi2GetReal(c, vr_p, ctypes.c_size_t(1), p)]
    res.fmi2FreeInstance(c)
    print(st, repr(p[0]))
""" % Q_IN)


@pytest.mark.parametrize("hidden", (False, True))
def test_two_binaries_loaded_with_rtld_global_run_their_own_model(tmp_path, hidden):
    """Without hidden visibility every internal symbol is exported; the per-FMU prefix still
    keeps each FMU on its own code (the defect was P_in = 0.0 with status OK)."""
    libs = []
    for model in (RCR, RES):
        ident = model.replace(".", "_")
        d = tmp_path / ident
        files = source_files(fmu_file(model, "2.0"), "2.0", d)
        so = d / f"{ident}.so"
        flags = ["-fvisibility=hidden"] if hidden else []
        subprocess.run([_cc(), "-std=c99", "-O2", "-fPIC", "-shared", *flags, "-I",
                        str(d / "sources"), *map(str, files), "-o", str(so), "-lm"], check=True)
        if not hidden:
            exported = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True,
                                      text=True, check=True).stdout
            internal = re.findall(r" T (\w+)", exported)
            assert any(n.startswith(f"{ident}_fmi2_") for n in internal)  # prefixed, exported
            assert not any(n.startswith("cm_") for n in internal)
        libs.append(str(so))
    guid = read_model_description(str(fmu_file(RES, "2.0"))).guid
    run = subprocess.run([sys.executable, "-c", _RTLD_SCRIPT, *libs, guid], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split()[-1] == repr(P_RES), run.stdout
    assert run.stdout.startswith("[0, 0, 0, 0, 0]"), run.stdout
