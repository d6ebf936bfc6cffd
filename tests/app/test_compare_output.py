"""`cosim compare` writes its table and figure into the output folder through the output-folder
rule (its helper results.atomic_directory had gone missing: the command ran every scenario and
then failed on an ImportError)."""

import os

from cli_helpers import tiny, write_scenario
from cosim.io.output_folder import MANIFEST, TMP_PREFIX


def test_compare_writes_its_files(cli, tmp_path):
    a = write_scenario(tmp_path / "proj", tiny(), "a.yaml")
    b = write_scenario(tmp_path / "proj", tiny(**{"outlet.R_d": "6 mmHg*s/ml"}), "b.yaml")
    out = tmp_path / "out"
    code, err = cli("compare", a, b, "--show", "radial@x2:P", "--out", out, "--quiet")
    assert code == 0, err
    names = set(os.listdir(out))
    assert "comparison.csv" in names and MANIFEST in names
    assert not [n for n in names if n.startswith(TMP_PREFIX)]
    rows = (out / "comparison.csv").read_text().splitlines()
    assert rows[0].startswith("scenario,quantity,mean") and len(rows) == 3
