"""Where the files cosim ships are: the FMUs, the Modelica sources, the shipped scenarios and the
bundled data.

In a source checkout (``cosim/`` beside ``pyproject.toml``) they are the checkout's top-level
folders ``fmus/``, ``modelica/``, ``scenarios/`` and ``data/``; in an installed wheel they are
package data under ``cosim/_shipped/`` (the build hook in ``setup.py`` copies the same four
folders there, unchanged: ``cosim/_shipped/fmus/fmi2/...``). Every other module asks this one,
so that both layouts work the same; relative paths between the folders (the FMU manifest's
``modelica/...`` sources) hold in both, from :func:`root`.

One model's FMU is :func:`fmu_file` (``fmus/fmi2/Cosim_Organs_Liver.fmu`` for
``Cosim.Organs.Liver``; :func:`fmu_location` where a build writes it), the one rule for an
FMU's path.

An installed package is read-only for cosim: :func:`fmu_build_folder` gives ``cosim build-fmus``
its default folder in a checkout only.
"""

from __future__ import annotations

from pathlib import Path

from cosim.core.errors import InputError

_PACKAGE = Path(__file__).resolve().parent.parent          # .../cosim
_CHECKOUT = _PACKAGE.parent
_SHIPPED = _PACKAGE / "_shipped"

#: the folders that ship with cosim (each a top-level folder of the checkout)
FOLDERS = ("fmus", "modelica", "scenarios", "data")


def source_checkout() -> Path | None:
    """The source checkout this cosim is imported from, or None for an installed wheel."""
    if (_CHECKOUT / "pyproject.toml").is_file() and (_CHECKOUT / "modelica").is_dir():
        return _CHECKOUT
    return None


def root() -> Path:
    """The folder that holds the shipped folders: the source checkout, or ``cosim/_shipped/``
    of an installed package."""
    checkout = source_checkout()
    return checkout if checkout is not None else _SHIPPED


def folder(name: str) -> Path:
    """The shipped folder ``name`` (one of :data:`FOLDERS`)."""
    if name not in FOLDERS:
        raise ValueError(f"unknown shipped folder {name!r}; allowed: {', '.join(FOLDERS)}")
    return root() / name


def fmus() -> Path:
    """cosim's FMUs (``fmi2/``, ``fmi3/``, ``manifest.json``); one model's is
    :func:`fmu_file`."""
    return folder("fmus")


FMI_VERSIONS = ("2.0", "3.0")


def fmu_name(model: str) -> str:
    """The file name of a model's FMU: the class name with ``_`` for ``.``
    (``Cosim.Organs.Liver`` -> ``Cosim_Organs_Liver.fmu``)."""
    return model.replace(".", "_") + ".fmu"


def fmu_location(model: str, fmi_version: str = "2.0", folder: Path | None = None) -> Path:
    """Where a model's FMU is (or a build writes it): ``<folder>/fmi2/<id>.fmu`` or
    ``fmi3/``, in :func:`fmus` unless another build ``folder`` is named."""
    if fmi_version not in FMI_VERSIONS:
        raise ValueError(f"fmi_version must be one of {FMI_VERSIONS}, not {fmi_version!r}")
    return (Path(folder) if folder is not None else fmus()) / f"fmi{fmi_version[0]}" \
        / fmu_name(model)


def fmu_file(model: str, fmi_version: str = "2.0", folder: Path | None = None) -> Path:
    """The built FMU of one of cosim's models (:func:`fmu_location`); :class:`InputError` if
    it is not built (naming the models that are)."""
    path = fmu_location(model, fmi_version, folder)
    sub = path.parent
    if not path.is_file():
        known = sorted(p.stem.replace("_", ".") for p in sub.glob("*.fmu"))
        raise InputError(f"the FMU of {model} is not built ({path} is missing)", key="fmu",
                         value=model, allowed=("one of " + ", ".join(known)) if known else
                         "run `cosim build-fmus` first")
    return path


def modelica() -> Path:
    """cosim's Modelica package (``Cosim/``)."""
    return folder("modelica")


def scenarios() -> Path:
    """The shipped scenarios."""
    return folder("scenarios")


def data() -> Path:
    """The bundled data (cohort, physiological reference values)."""
    return folder("data")


def fmu_build_folder() -> Path:
    """Where ``cosim build-fmus`` writes when no folder is named: the checkout's ``fmus/``. An
    installed package has no such default (its FMUs are part of the installation, and a build
    must not replace them unasked): :class:`InputError` asking for ``--out``."""
    if source_checkout() is not None:
        return fmus()
    raise InputError(f"this cosim is an installed package: its FMUs in {fmus()} belong to the "
                     "installation and are not rebuilt in place", key="--out",
                     allowed="a folder of your own to build into (cosim build-fmus --out DIR; a "
                             "scenario then names an FMU by its path, components.<name>.fmu: "
                             "DIR/fmi2/<id>.fmu)")
