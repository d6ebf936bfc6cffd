"""Fixtures shared by several test folders: the FMUs built once per session from modelica/
(tests/lumped, tests/fmi), and the command-line corpus's ``cli`` (helpers: cli_helpers.py;
tests/cli, tests/app, tests/io)."""
from __future__ import annotations

from pathlib import Path

import pytest

NATIVE = ("x86_64-linux",)


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """A fresh build of every FMU (FMI 2.0 and 3.0) from the current Modelica sources, with
    the native binary only (the cross-compiled ones are tested on the shipped fmus/)."""
    from cosim.lumped.build import build_fmus     # imported on use, as fmu_file below

    out = tmp_path_factory.mktemp("fmus")
    build_fmus(out, log=lambda msg: None, platforms=NATIVE)
    return out


@pytest.fixture(scope="session")
def fmu_path(fmu_dir):
    """fmu_path("Cosim.Organs.Liver", "3.0") -> path of the built FMU."""
    from cosim.core.resources import fmu_file

    def path(class_name: str, fmi_version: str) -> Path:
        return fmu_file(class_name, fmi_version, folder=fmu_dir)

    return path


@pytest.fixture
def cli(capsys):
    from cli_helpers import Cli     # imported on use: other folders' runs load no cosim.cli

    return Cli(capsys)
