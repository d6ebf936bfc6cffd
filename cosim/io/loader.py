"""Reading a scenario file: cosim's own format or an openBF network file, told apart by its keys."""

from __future__ import annotations

from pathlib import Path

from cosim.core.errors import InputError
from cosim.io import openbf
from cosim.io.yaml_file import read_yaml


def load(path: str | Path, *, limits: bool = True):
    """Read and validate a scenario file: cosim's format (:class:`cosim.io.scenario.Scenario`)
    or an openBF network file (:class:`cosim.io.openbf.OpenBFScenario`).

    ``limits``: refuse a grid whose memory passes :data:`cosim.io.limits.MAX_MEMORY` (a grid
    beyond the machine's memory is always refused)."""
    path = Path(path)
    if not path.is_file():
        raise InputError("scenario file not found" if not path.exists() else
                         "the scenario is not a file", source=str(path))
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise InputError("a scenario file must be a YAML mapping of keys to values",
                         source=str(path))
    if openbf.is_openbf(data):
        return openbf.load(path, data)
    # (function-level: cosim's format needs its schema, pydantic, which an openBF file does not
    # need: about a tenth of a second of its start-up)
    from cosim.io import scenario
    return scenario.from_data(path, data, limits=limits)
