"""An FMU file before anything runs: the archive, its model description, its binary, its flags.

Each check raises the exception that the caller's ``err(what, key=None, value=None,
allowed=None)`` makes, so that a scenario's component reports the file, the key and what is
allowed in one message (:class:`cosim.fmi.fmu.FMUComponent`), and other callers their own;
:func:`input_error` makes a plain :class:`~cosim.core.errors.InputError` naming the file.

* :func:`check_archive`: a zip archive, no path that is absolute or leaves the FMU, a
  ``modelDescription.xml``;
* :func:`read_description`: the model description (fmpy's reader), FMI 2.0 or 3.0, with a
  co-simulation interface;
* :func:`check_binary`: a binary for this machine's platform
  (``binaries/<platform>/<modelIdentifier>.<so|dylib|dll>``);
* :func:`capabilities`: the co-simulation flags cosim relies on;
* :func:`extracted`: the archive unpacked into a private temporary folder, removed afterwards.
"""

from __future__ import annotations

import contextlib
import posixpath
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

from cosim.core.errors import InputError

ErrorMaker = Callable[..., Exception]
"""``err(what, key=None, value=None, allowed=None) -> Exception``."""


def input_error(path: str | Path) -> ErrorMaker:
    """An ``err`` whose errors are :class:`InputError` naming the FMU file."""
    path = Path(path)

    def err(what, key=None, value=None, allowed=None):
        return InputError(f"FMU {path.name}: {what}", source=str(path), key=key, value=value,
                          allowed=allowed)
    return err


def check_archive(path: Path, err: ErrorMaker) -> tuple[list[str], bytes]:
    """The archive's member names and its ``modelDescription.xml``, checked: the file exists,
    is a zip archive, has no absolute path or path that leaves the FMU, has a model
    description."""
    path = Path(path)
    if not path.is_file():
        raise err("file not found", value=str(path))
    if not zipfile.is_zipfile(path):
        raise err("not an FMU: the file is not a zip archive", value=str(path))
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        for n in names:
            parts = n.replace("\\", "/").split("/")
            if n.startswith(("/", "\\")) or posixpath.isabs(n) or ".." in parts or ":" in parts[0]:
                raise err("unsafe path in the archive (absolute or leaving the FMU)",
                          value=n, allowed="relative paths inside the FMU")
        if "modelDescription.xml" not in names:
            raise err("not an FMU: no modelDescription.xml in the archive")
        return names, z.read("modelDescription.xml")


def read_description(path: Path, err: ErrorMaker, *, validate: bool = False):
    """fmpy's model description of the FMU, checked: FMI 2.0 or 3.0, with a co-simulation
    interface."""
    from fmpy import read_model_description   # fmpy only once an FMU is read (start-up time)
    try:
        md = read_model_description(str(path), validate=validate)
    except Exception as e:  # fmpy raises plain exceptions for malformed XML
        raise err(f"cannot read modelDescription.xml: {e}") from None
    if md.fmiVersion not in ("2.0", "3.0"):
        raise err("unsupported FMI version", value=md.fmiVersion, allowed="2.0, 3.0")
    if md.coSimulation is None:
        raise err("the FMU has no co-simulation interface (Model Exchange only)",
                  allowed="an FMI 2.0 or 3.0 co-simulation FMU")
    return md


def platform_folder(fmi_version: str) -> str:
    """This machine's folder under ``binaries/``: FMI 2.0's platform (``linux64``) or FMI
    3.0's platform tuple (``x86_64-linux``)."""
    from fmpy import platform, platform_tuple
    return platform if fmi_version == "2.0" else platform_tuple


def binary_name(fmi_version: str, identifier: str) -> str:
    """The archive path of the binary for this machine: ``binaries/<platform>/<id><ext>``."""
    plat = platform_folder(fmi_version)
    ext = {"linux": ".so", "darwin": ".dylib", "win": ".dll"}
    suffix = next((s for k, s in ext.items() if k in plat), ".so")
    return f"binaries/{plat}/{identifier}{suffix}"


def check_binary(names: list[str], fmi_version: str, identifier: str, err: ErrorMaker) -> str:
    """The archive path of the binary for this platform; raises if the FMU has none."""
    binary = binary_name(fmi_version, identifier)
    if binary not in names:
        plat = platform_folder(fmi_version)
        have = sorted({n.split("/")[1] for n in names
                       if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]})
        raise err(f"no binary for this platform ({binary} is missing)",
                  allowed="FMUs with binaries for " + plat
                  + (f"; this one has: {', '.join(have)}" if have else
                     "; this one has no binaries"))
    return binary


@dataclass(frozen=True)
class Capabilities:
    """The co-simulation flags of a model description that cosim relies on."""

    can_state: bool              # canGetAndSetFMUstate (2.0) / canGetAndSetFMUState (3.0)
    has_derivatives: bool        # providesDirectionalDerivative(s)
    variable_step: bool          # canHandleVariableCommunicationStepSize
    once_per_process: bool       # canBeInstantiatedOnlyOncePerProcess


def capabilities(xml: bytes, fmi_version: str) -> Capabilities:
    """The flags of the ``<CoSimulation>`` element (absent flags are false)."""
    cs = ET.fromstring(xml).find("CoSimulation")
    attr = (lambda k: (cs.get(k) or "false").lower() == "true")
    if fmi_version == "2.0":
        state, deriv = attr("canGetAndSetFMUstate"), attr("providesDirectionalDerivative")
    else:
        state, deriv = attr("canGetAndSetFMUState"), attr("providesDirectionalDerivatives")
    return Capabilities(state, deriv, attr("canHandleVariableCommunicationStepSize"),
                        attr("canBeInstantiatedOnlyOncePerProcess"))


def extract(path: Path, prefix: str = "cosim-fmu-") -> Path:
    """Unpack the FMU into a new private temporary folder (the caller removes it)."""
    from fmpy import extract as fmpy_extract   # fmpy only once an FMU is read (start-up time)
    tmp = tempfile.mkdtemp(prefix=prefix)
    try:
        return Path(fmpy_extract(str(path), unzipdir=tmp))
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def extracted(path: Path, prefix: str = "cosim-fmu-") -> Iterator[Path]:
    """``with extracted(fmu) as folder:`` the unpacked FMU, removed at the end."""
    folder = extract(path, prefix)
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)
