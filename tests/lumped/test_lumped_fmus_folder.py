"""The repository's fmus/ folder (written by the set-up's `cosim build-fmus`) is up to date:
every FMU has the hash recorded in the manifest and was built from the current .mo source."""
from __future__ import annotations

import hashlib
import json

import pytest

from cosim.core import resources
from cosim.lumped.build import MODELS, package_hash


def test_fmus_folder_matches_manifest_and_sources():
    folder = resources.fmus()
    manifest_path = folder / "manifest.json"
    if not manifest_path.is_file():
        pytest.fail("fmus/manifest.json is missing: run `cosim build-fmus` (README set-up)")
    manifest = json.loads(manifest_path.read_text())
    assert {e["model"] for e in manifest["fmus"]} == set(MODELS)
    for e in manifest["fmus"]:
        fmu = folder / e["file"]
        assert hashlib.sha256(fmu.read_bytes()).hexdigest() == e["sha256"], fmu
        src = resources.root() / e["source"]
        assert hashlib.sha256(src.read_bytes()).hexdigest() == e["source_sha256"], \
            f"{src} changed since fmus/ was built: run `cosim build-fmus`"
    assert manifest["modelica_packages_sha256"]["Cosim"] == package_hash(resources.modelica(),
                                                                          "Cosim")


def test_fmu_file_finds_the_built_fmus(tmp_path):
    from cosim.core.errors import InputError
    from cosim.core.resources import fmu_file

    assert fmu_file("Cosim.Organs.Liver") == resources.fmus() / "fmi2" / "Cosim_Organs_Liver.fmu"
    assert fmu_file("Cosim.Organs.Liver", "3.0").parent.name == "fmi3"
    with pytest.raises(InputError, match="the FMU of Cosim.Organs.Spleen is not built") as e:
        fmu_file("Cosim.Organs.Spleen")
    assert "Cosim.Organs.Liver" in e.value.allowed       # the models that are built
    with pytest.raises(InputError, match="run `cosim build-fmus` first"):
        fmu_file("Cosim.Organs.Liver", folder=tmp_path)    # a build folder of the user's
    with pytest.raises(ValueError):
        fmu_file("Cosim.Organs.Liver", "1.0")
