"""The build: reproducible FMUs, manifest, parameter sets, errors that name the model and
the equation, and the fallback route producing the same FMU behaviour."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from cosim.core import resources
from cosim.fmi.instance import FMUInstance
from cosim.lumped import build as build_mod
from cosim.lumped import parameter_sets
from cosim.lumped.build import MODELS, build_fmus
from cosim.lumped.errors import BuildError
from tests.conftest import NATIVE

DATA = Path(__file__).parent / "data"


def test_manifest_lists_every_fmu_with_hash_tools_and_source(fmu_dir):
    manifest = json.loads((fmu_dir / "manifest.json").read_text())
    assert {(e["model"], e["fmi_version"]) for e in manifest["fmus"]} == \
        {(m, v) for m in MODELS for v in ("2.0", "3.0")}
    for e in manifest["fmus"]:
        data = (fmu_dir / e["file"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == e["sha256"]
        src = resources.root() / e["source"]
        assert src.is_file() and src.suffix == ".mo"
        assert hashlib.sha256(src.read_bytes()).hexdigest() == e["source_sha256"]
        assert e["route"] == "rumoca+casadi"
    for tool in ("cosim", "rumoca", "casadi", "cc", "python"):
        assert manifest["tools"][tool]


def test_build_is_reproducible(fmu_dir, tmp_path):
    build_fmus(tmp_path, log=lambda m: None, platforms=NATIVE)
    for f in sorted(fmu_dir.rglob("*")):
        if f.is_file():
            assert (tmp_path / f.relative_to(fmu_dir)).read_bytes() == f.read_bytes(), f.name


def test_parameter_sets(fmu_dir, fmu_path):
    paper = parameter_sets.get("LiverPaper", fmu_dir)
    physio = parameter_sets.get("Cosim.ParameterSets.LiverPhysiological", fmu_dir)
    assert paper.base == physio.base == "Cosim.Organs.Liver"
    assert paper.parameters["C_l"] == 1.0e-5  # 1.5 cm^5/dyn total for 1.5 kg (ERRATA 13)
    assert physio.parameters["C_l"] * physio.parameters["M"] == pytest.approx(1.125e-8)
    rcr = parameter_sets.get("RCRPaperHepaticArtery", fmu_dir)
    assert rcr.base == "Cosim.Terminals.RCR"
    assert rcr.parameters["C"] == 4.0e-10  # 4e-5 cm^5/dyn
    assert rcr.parameters["R_p"] == pytest.approx(0.1 * (rcr.parameters["R_p"] + rcr.parameters["R_d"]))
    with pytest.raises(KeyError, match="known"):
        parameter_sets.get("NoSuchSet", fmu_dir)
    # the paper's set runs; its time constant C_l M / G is about 35 s (implausible)
    p = paper.parameters
    g = 1 / p["R_ha"] + 1 / p["R_pv"] + 1 / p["R_l"]
    assert p["C_l"] * p["M"] / g == pytest.approx(35.3, rel=1e-2)
    with FMUInstance(fmu_path("Cosim.Organs.Liver", "2.0"), parameters=dict(p),
                     inputs={"P_a": 12000.0, "P_pv": 800.0, "P_v": 450.0}) as fmu:
        fmu.step(1.0)
        # P_t = P_pv - 0.8 (P_pv - P_v) = 520 Pa is the steady state of the paper's set
        assert fmu.get("P_t_1")[0] == pytest.approx(520.0, rel=1e-9)
        assert fmu.get("Q_pv")[0] == pytest.approx(3 * fmu.get("Q_a")[0], rel=1e-9)


def test_untranslatable_equation_names_model_and_equation(tmp_path):
    with pytest.raises(BuildError) as err:
        build_fmus(tmp_path, log=lambda m: None, mo_root=DATA, models=("Extra.Implicit",))
    msg = str(err.value)
    assert msg.startswith("Extra.Implicit: cannot translate the equation")
    assert "der(P)" in msg and "C *" in msg


def test_time_dependent_model_is_refused_with_a_reason(tmp_path):
    with pytest.raises(BuildError, match="Extra.TimeDependent: the equations depend on time"):
        build_fmus(tmp_path, log=lambda m: None, mo_root=DATA, models=("Extra.TimeDependent",))


def test_syntax_error_names_file_and_line(tmp_path):
    pkg = tmp_path / "mo" / "Broken"
    pkg.mkdir(parents=True)
    (pkg / "package.mo").write_text(
        'package Broken\n  model M "m"\n    parameter Real a = 1\n    Real x(start = 0);\n'
        "  equation\n    der(x) = -a*x;\n  end M;\nend Broken;\n")
    with pytest.raises(BuildError) as err:
        build_fmus(tmp_path / "out", log=lambda m: None, mo_root=tmp_path / "mo",
                   models=("Broken.M",))
    assert "Broken.M" in str(err.value) and "package.mo:4:5" in str(err.value)


def test_fallback_route_gives_the_same_fmu_behaviour(fmu_path, tmp_path, monkeypatch):
    """If translation fails, the build uses the Python model and says so in the manifest."""
    def failing(mo_root, class_name):
        raise BuildError(f"{class_name}: simulated translation failure")

    messages = []
    monkeypatch.setattr(build_mod, "translate", failing)
    build_fmus(tmp_path, log=messages.append, models=("Cosim.Organs.Liver",), platforms=NATIVE)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert {e["route"] for e in manifest["fmus"]} == {"casadi-fallback"}
    assert any("using the CasADi model built in Python" in m for m in messages)
    outs = ["P_t_1", "Q_a", "Q_pv", "Q_v", "Q_v_2"]
    for version in ("2.0", "3.0"):
        res = []
        for path in (fmu_path("Cosim.Organs.Liver", version),
                     tmp_path / f"fmi{version[0]}" / "Cosim_Organs_Liver.fmu"):
            with FMUInstance(path, parameters={"P_t_1_0": 0.0}) as fmu:
                rows = []
                for k in range(100):
                    fmu.set({"P_a": 12000.0 + 100.0 * k})
                    fmu.step(1e-3)
                    rows.append(fmu.get(*outs))
            res.append(np.array(rows))
        np.testing.assert_allclose(res[0], res[1], rtol=1e-13, atol=0)


def test_openmodelica_route_is_used_when_omc_is_on_path(tmp_path, monkeypatch):
    """With `omc` on PATH the build also exports FMI 2.0 FMUs with it. OpenModelica cannot be
    installed here, so a stand-in `omc` records the script it is given and writes an FMU."""
    import os
    import stat
    import sys

    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "omc"
    fake.write_text(
        f"#!{sys.executable}\n"
        "import re, sys, zipfile, pathlib\n"
        "if sys.argv[1] == '--version':\n"
        "    print('OpenModelica v0.0.0-stand-in'); sys.exit(0)\n"
        "text = pathlib.Path(sys.argv[1]).read_text()\n"
        f"pathlib.Path({str(tmp_path / 'script.mos')!r}).write_text(text)\n"
        "prefix = re.search(r'fileNamePrefix=\"(\\w+)\"', text).group(1)\n"
        "with zipfile.ZipFile(prefix + '.fmu', 'w') as z:\n"
        "    z.writestr('modelDescription.xml', '<fmiModelDescription/>')\n")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.delenv("COSIM_USE_OMC", raising=False)
    build_fmus(tmp_path / "out", log=lambda m: None, models=("Cosim.Terminals.Resistance",),
               platforms=NATIVE)
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    omc_entries = [e for e in manifest["fmus"] if e["route"] == "openmodelica"]
    assert [e["file"] for e in omc_entries] == ["omc/fmi2/Cosim_Terminals_Resistance.fmu"]
    assert manifest["tools"]["openmodelica"] == "OpenModelica v0.0.0-stand-in"
    script = (tmp_path / "script.mos").read_text()
    assert 'buildModelFMU(Cosim.Terminals.Resistance, version="2.0", fmuType="me_cs"' in script
    assert "modelica/Cosim/package.mo" in script
    # the FMUs of the rumoca/CasADi route are still built and listed
    assert {e["route"] for e in manifest["fmus"]} == {"openmodelica", "rumoca+casadi"}


def test_cli_build_fmus(tmp_path):
    """`cosim build-fmus --out DIR` (the CLI contract) writes every FMU and the manifest."""
    import subprocess
    import sys

    import os

    proc = subprocess.run([sys.executable, "-c", "import sys; from cosim.cli import main; "
                           "sys.exit(main(['build-fmus', '--out', sys.argv[1]]))", str(tmp_path)],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "COSIM_FMU_PLATFORMS": ",".join(NATIVE)})
    assert proc.returncode == 0, proc.stderr
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert len(manifest["fmus"]) == 2 * len(MODELS)
    assert all((tmp_path / e["file"]).is_file() for e in manifest["fmus"])
    assert {p for e in manifest["fmus"] for p in e["platforms"]} == {"linux64", "x86_64-linux"}


def test_parameter_sets_are_checked_against_their_model():
    from cosim.lumped.build import check_parameter_sets
    from cosim.lumped.fallback import liver

    model = liver()
    good = {"base": model.class_name, "parameters": {"M": 1.5}}
    check_parameter_sets({"Good": good}, {model.class_name: model})
    with pytest.raises(BuildError, match="Bad: invalid for Cosim.Organs.Liver: M_1 \\+ M_2"):
        check_parameter_sets({"Bad": {"base": model.class_name, "parameters": {"M": 2.0}}},
                             {model.class_name: model})
    with pytest.raises(BuildError, match="Neg: parameter R_l = -1.0 is outside"):
        check_parameter_sets({"Neg": {"base": model.class_name, "parameters": {"R_l": -1.0}}},
                             {model.class_name: model})
