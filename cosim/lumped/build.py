"""``cosim build-fmus``: build every model of ``modelica/`` into FMI 2.0 and FMI 3.0 FMUs.

For each model class:

1. translate the Modelica source (rumoca -> Base Modelica -> CasADi, :mod:`.translate`);
   if that fails and a Python fallback exists (:mod:`.fallback`), use the fallback and say so;
2. generate the C code of the model functions and Jacobians with CasADi (:mod:`.codegen`);
3. for FMI 2.0 (Model Exchange + Co-Simulation) and FMI 3.0 (Co-Simulation + Model Exchange):
   write ``modelDescription.xml`` (:mod:`.fmi_xml`), compile the sources with the system C
   compiler and zip the FMU with its sources (:mod:`.package`);
4. check each FMU as a run reads it, through cosim's FMI layer (:func:`check_fmu`).

``out_dir`` receives ``fmi2/<id>.fmu``, ``fmi3/<id>.fmu`` (``<id>`` is the class name with
``_`` for ``.``), ``parameter_sets.json`` (named parameter sets read from
``Cosim.ParameterSets``) and ``manifest.json`` (sha256, FMI version, tools and versions,
source file of every FMU). No time stamps are written: the same sources and tools give
byte-identical outputs.
"""
from __future__ import annotations

import hashlib
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import zipfile
from concurrent.futures import ThreadPoolExecutor
from importlib import metadata
from pathlib import Path
from typing import Callable

import casadi as ca
import numpy as np

from cosim.core import resources
from cosim.core.errors import InputError
from cosim.fmi import archive
from cosim.fmi.instance import FMUError, FMUInstance

from . import codegen, fmi_xml, fmu_docs, omc, package
from .errors import BuildError
from .fallback import FALLBACKS
from .model import LumpedModel
from .translate import load_rumoca, rumoca_version, translate

#: packages whose classes (listed in their package.order) are built into FMUs
FMU_PACKAGES = ("Cosim.Terminals", "Cosim.Organs")
FMI_VERSIONS = resources.FMI_VERSIONS
PARAMETER_SET_PACKAGE = "Cosim.ParameterSets"


def default_modelica_root() -> Path:
    return resources.modelica()


def cosim_version() -> str:
    try:
        return metadata.version("cosim")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        return "unknown"


def tool_versions() -> dict[str, str]:
    import fmpy

    return {
        "cosim": cosim_version(),
        "python": platform.python_version(),
        "rumoca": rumoca_version(),
        "casadi": ca.__version__,
        "fmi_headers": f"fmpy {fmpy.__version__} c-code",
        "cc": package.compiler_version(),
    }


def discover_models(mo_root: Path, packages: tuple[str, ...] = FMU_PACKAGES) -> tuple[str, ...]:
    """The classes to build: every entry of the ``package.order`` of each package."""
    models = []
    for pkg in packages:
        order = mo_root.joinpath(*pkg.split(".")) / "package.order"
        if not order.is_file():
            raise BuildError(f"{pkg}: no package.order at {order}")
        models += [f"{pkg}.{name}" for name in order.read_text().split()]
    return tuple(models)


_SHIPPED_MODELICA = resources.modelica()
#: the model classes of the shipped modelica/ folder (:func:`cosim.core.resources.modelica`)
MODELS = discover_models(_SHIPPED_MODELICA) if (_SHIPPED_MODELICA / "Cosim").is_dir() else ()


def source_file(mo_root: Path, class_name: str) -> Path:
    """The .mo file that defines a class: ``A/B/C.mo``, else ``A/B/package.mo`` (and so on up)."""
    parts = class_name.split(".")
    for n in range(len(parts), 0, -1):
        folder = mo_root.joinpath(*parts[:n - 1])
        for path in (folder / f"{parts[n - 1]}.mo", folder / parts[n - 1] / "package.mo"):
            if path.is_file() and re.search(rf"\b(model|block|class)\s+{parts[-1]}\b",
                                            path.read_text()):
                return path
    raise BuildError(f"{class_name}: no source file under {mo_root}")


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def package_hash(mo_root: Path, top: str) -> str:
    """sha256 over every file of the Modelica package ``top`` (paths and contents)."""
    h = hashlib.sha256()
    for f in sorted((mo_root / top).rglob("*")):
        if f.is_file():
            h.update(f.relative_to(mo_root).as_posix().encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def load_model(class_name: str, mo_root: Path, log: Callable[[str], None] = print) -> LumpedModel:
    """The symbolic model of ``class_name``: translated, or the Python fallback if that fails."""
    try:
        return translate(mo_root, class_name)
    except BuildError as e:
        if class_name not in FALLBACKS:
            raise
        log(f"warning: {e}\n  -> using the CasADi model built in Python "
            f"(cosim.lumped.fallback) for {class_name}")
        model = FALLBACKS[class_name]()
        model.notes.append(f"translation failed: {e}")
        return model


def generation_tool(model: LumpedModel, tools: dict[str, str]) -> str:
    route = ("rumoca " + tools["rumoca"] + " + CasADi " + tools["casadi"]
             if model.route == "rumoca+casadi" else "CasADi " + tools["casadi"] + " (Python fallback)")
    return f"cosim {tools['cosim']} build-fmus ({route}; own FMI implementation)"


def build_fmu(model: LumpedModel, fmi_version: str, out_dir: Path, tools: dict[str, str],
              targets: tuple = package.TARGETS, sets: dict[str, dict] | None = None) -> Path:
    """Build one FMU of ``model`` for ``fmi_version`` into ``out_dir`` with a binary for each
    of ``targets`` (compiled in parallel); return its path."""
    ident = fmi_xml.model_identifier(model)
    tool = generation_tool(model, tools)
    with tempfile.TemporaryDirectory(prefix="cosim-fmu-") as tmp:
        src = Path(tmp) / "sources"
        c_files, guid = codegen.write_sources(model, src, fmi_version)
        files: dict[str, bytes] = {}
        if fmi_version == "2.0":
            xml = fmi_xml.model_description_fmi2(model, guid, tool, tools["cosim"], c_files)
        else:
            xml = fmi_xml.model_description_fmi3(model, guid, tool, tools["cosim"])
            (src / "buildDescription.xml").write_text(fmi_xml.build_description_fmi3(model, c_files))
        files["modelDescription.xml"] = xml.encode()
        for f in sorted(src.iterdir()):
            files[f"sources/{f.name}"] = f.read_bytes()
        with ThreadPoolExecutor(max_workers=2) as pool:
            built = pool.map(lambda t: package.compile_shared(src, c_files, ident,
                                                              model.class_name, t), targets)
            for target, binary in zip(targets, built):
                folder = package.target_folder(target, fmi_version)
                files[f"binaries/{folder}/{ident}{target.ext}"] = binary
        header = (src / ("fmi2Functions.h" if fmi_version == "2.0" else "fmi3Functions.h")).read_text()
        files.update(fmu_docs.license_files(header))
        lay = fmi_xml._Layout(model)
        page = fmu_docs.index_html(model, fmi_version, guid, lay.rows, lay.nominal, sets or {},
                                   sorted(n for n in files if n.startswith("binaries/"))).encode()
        files["documentation/index.html"] = page
        if fmi_version == "2.0":
            files["documentation/_main.html"] = page  # the FMI 2.0 entry point
    path = resources.fmu_location(model.class_name, fmi_version, out_dir)
    package.write_fmu(path, files)
    return path


def check_fmu(path: Path, class_name: str) -> None:
    """The built FMU as a scenario's run reads it (:mod:`cosim.fmi`): the archive, the model
    description (FMI 2.0 or 3.0, co-simulation) and, where the FMU has a binary for this
    machine, one instance instantiated and initialized with the model's start values, then
    freed. :class:`BuildError` naming the model and the FMU if any of it fails."""
    def err(what, key=None, value=None, allowed=None):
        return BuildError(f"{class_name}: the built FMU {path} fails cosim's check: {what}"
                          + (f" ({value})" if value is not None else ""))
    names, _ = archive.check_archive(path, err)
    md = archive.read_description(path, err)
    if archive.binary_name(md.fmiVersion, md.coSimulation.modelIdentifier) not in names:
        return   # no binary for this machine in this build (a cross build)
    try:
        FMUInstance(path, validate=False).close()
    except FMUError as e:
        raise err(str(e)) from None


def parameter_sets(mo_root: Path) -> dict[str, dict]:
    """Named parameter sets: the classes of ``Cosim.ParameterSets``, flattened by rumoca.

    Each is a model that only ``extends`` a base model with parameter modifications; the
    result maps the class name to its base class, description, source and parameter values.
    """
    folder = mo_root.joinpath(*PARAMETER_SET_PACKAGE.split("."))
    if not (folder / "package.order").is_file():
        return {}
    order = (folder / "package.order").read_text().split()
    sets = {}
    for name in order:
        path = folder / f"{name}.mo"
        text = path.read_text()
        base = re.search(r"^\s*extends\s+([\w.]+)\s*\(", text, flags=re.M)
        descr = re.search(rf'model\s+{name}\s+"((?:[^"\\]|\\.)*)"', text)
        if not base:
            raise BuildError(f"{PARAMETER_SET_PACKAGE}.{name}: a parameter set must extend a model")
        rm = load_rumoca(mo_root, f"{PARAMETER_SET_PACKAGE}.{name}")
        sets[f"{PARAMETER_SET_PACKAGE}.{name}"] = {
            "base": base.group(1),
            "description": descr.group(1) if descr else "",
            "source": path.relative_to(mo_root.parent).as_posix(),
            "parameters": {p.name: p.value for p in rm.parameters},
        }
    return sets


def check_parameter_sets(sets: dict[str, dict], models: dict[str, LumpedModel]) -> None:
    """Each set must be valid for its base model: bounds (min/max) and the model's asserts."""
    for name, ps in sets.items():
        model = models.get(ps["base"])
        if model is None:
            continue  # base model not built in this run
        values = dict(ps["parameters"])
        for v in model.parameters:
            x = values.get(v.name, v.start)
            if (v.min is not None and x < v.min) or (v.max is not None and x > v.max):
                raise BuildError(f"{name}: parameter {v.name} = {x} is outside "
                                 f"[{v.min}, {v.max}] of {model.class_name}")
        p = [values.get(v.name, v.start) for v in model.parameters]
        checks = np.array(model.functions()["cm_chk"](p)).ravel()
        for ok, info in zip(checks, model.check_info):
            if ok < 0.5:
                raise BuildError(f"{name}: invalid for {model.class_name}: {info.message}")


def build_fmus(out_dir: Path, log: Callable[[str], None] = print,
               mo_root: Path | None = None, models: tuple[str, ...] | None = None,
               platforms: tuple[str, ...] | None = None) -> list[Path]:
    """Build every model of ``models`` into FMI 2.0 and FMI 3.0 FMUs under ``out_dir``.

    ``models`` defaults to the classes listed in the ``package.order`` files of
    :data:`FMU_PACKAGES` under ``mo_root`` (default: the repository's ``modelica/``).
    ``platforms`` (FMI 3.0 platform tuples) defaults to the comma-separated list in
    ``$COSIM_FMU_PLATFORMS`` if set, else every platform of :data:`package.TARGETS`
    (x86_64-linux, x86_64-windows, aarch64-linux).

    Writes ``manifest.json`` and ``parameter_sets.json`` next to the FMUs and returns the FMU
    paths. Raises :class:`BuildError` (naming the model) if a model cannot be built.
    """
    mo_root = Path(mo_root) if mo_root is not None else default_modelica_root()
    out_dir = Path(out_dir)
    if models is None:
        models = discover_models(mo_root)
    out_dir.mkdir(parents=True, exist_ok=True)
    tools = tool_versions()
    if platforms is None and os.environ.get("COSIM_FMU_PLATFORMS"):
        platforms = tuple(p.strip() for p in os.environ["COSIM_FMU_PLATFORMS"].split(","))
    targets = tuple(t for t in package.TARGETS if platforms is None or t.name in platforms)
    if not targets:
        raise BuildError(f"unknown platforms {platforms}; known: "
                         f"{[t.name for t in package.TARGETS]}")
    for t in targets[1:]:
        tools[f"cc {t.name}"] = package.target_compiler_version(t)
    log(f"building FMUs from {mo_root} into {out_dir} (rumoca {tools['rumoca']}, "
        f"CasADi {tools['casadi']}, {tools['cc']})")
    entries, paths, built_models = [], [], []
    toolchains = {}
    for t in targets:
        version = package.target_compiler_version(t)
        for fmi_version in FMI_VERSIONS:
            toolchains[package.target_folder(t, fmi_version)] = version
    sets = parameter_sets(mo_root)
    for class_name in models:
        model = load_model(class_name, mo_root, log)
        built_models.append(model)
        src = source_file(mo_root, class_name)
        for version in FMI_VERSIONS:
            path = build_fmu(model, version, out_dir, tools, targets, sets)
            check_fmu(path, class_name)
            data = path.read_bytes()
            with zipfile.ZipFile(path) as z:
                binaries = [{"file": n, "platform": n.split("/")[1],
                             "sha256": _sha256(z.read(n)),
                             "toolchain": toolchains[n.split("/")[1]]}
                            for n in sorted(z.namelist()) if n.startswith("binaries/")]
            entries.append({
                "file": path.relative_to(out_dir).as_posix(),
                "model": class_name,
                "fmi_version": version,
                "interfaces": ["ModelExchange", "CoSimulation"],
                "platforms": [b["platform"] for b in binaries],
                "binaries": binaries,
                "sha256": _sha256(data),
                "route": model.route,
                "source": src.relative_to(mo_root.parent).as_posix(),
                "source_sha256": _sha256(src.read_bytes()),
                "notes": model.notes,
            })
            paths.append(path)
            log(f"  {class_name} -> {path} (FMI {version}, {model.route})")
    omc_exe = omc.find_omc()
    if omc_exe:
        tools["openmodelica"] = omc.omc_version(omc_exe)
        log(f"OpenModelica found ({tools['openmodelica']}): exporting FMI 2.0 FMUs with it too")
        for class_name in models:
            try:
                path = omc.export_fmi2(omc_exe, mo_root, class_name, out_dir)
            except (BuildError, subprocess.SubprocessError, OSError) as err:
                # OpenModelica's FMUs are extras: cosim's own FMUs are built already
                log(f"  {class_name}: OpenModelica export failed, skipped ({err})")
                continue
            src = source_file(mo_root, class_name)
            entries.append({
                "file": path.relative_to(out_dir).as_posix(), "model": class_name,
                "fmi_version": "2.0", "interfaces": ["ModelExchange", "CoSimulation"],
                "platforms": [], "sha256": _sha256(path.read_bytes()), "route": "openmodelica",
                "source": src.relative_to(mo_root.parent).as_posix(),
                "source_sha256": _sha256(src.read_bytes()), "notes": [tools["openmodelica"]],
            })
            log(f"  {class_name} -> {path} (FMI 2.0, OpenModelica)")
    check_parameter_sets(sets, {m.class_name: m for m in built_models})
    (out_dir / "parameter_sets.json").write_text(json.dumps(sets, indent=2, sort_keys=True) + "\n")
    manifest = {
        "generator": "cosim build-fmus (cosim.lumped.build)",
        "tools": tools,
        "modelica_packages_sha256": {top: package_hash(mo_root, top)
                                     for top in sorted({m.split(".")[0] for m in models})},
        "integrator": "exponential Rosenbrock-Euler (exact for linear models with inputs held "
                      "over the step; order 2 otherwise; L-stable)",
        "fmus": entries,
        "parameter_sets": "parameter_sets.json",
    }
    (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return paths


def main(argv: list[str] | None = None) -> int:  # pragma: no cover - thin wrapper
    """``python -m cosim.lumped.build [OUT_DIR]`` (the CLI is ``cosim build-fmus``)."""
    args = sys.argv[1:] if argv is None else argv
    try:
        build_fmus(Path(args[0]) if args else resources.fmu_build_folder())
    except (BuildError, InputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
