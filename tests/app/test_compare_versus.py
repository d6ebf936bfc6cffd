"""`cosim compare --versus/--measured`: the means against one value per scenario, with measured
relative changes drawn on the first scenario's mean (the hepatectomy figure, docs/hepatectomy.md)."""

import csv
import json

import numpy as np
import pytest

from cosim.app.compare import parse_versus, read_measured
from cosim.core.errors import InputError
from cli_helpers import TINY, tiny, write_scenario

SHOW = ["radial@x2:P", "mid:Q"]


def _two(tmp_path):
    a = write_scenario(tmp_path / "p", TINY, "a.yaml")
    b = write_scenario(tmp_path / "p", tiny(**{"vessels.E": "600 kPa"}), "b.yaml")
    return a, b


def _measured(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity", "x", "change_percent", "sd_percent", "label"])
        w.writerows(rows)
    return path


def test_versus_writes_the_figure_of_the_means_with_the_measured_points(tmp_path, cli):
    a, b = _two(tmp_path)
    data = _measured(tmp_path / "m.csv", [["radial@x2:P", "2", "10", "5", "study A"],
                                          ["other.P", "1", "3", "", "not shown"]])
    out = tmp_path / "out"
    code, err = cli("compare", a, b, "--show", *SHOW, "--out", out,
                    "--versus", "stiffness [x]=1,2", "--measured", data)
    assert code == 0, err
    listed = json.loads((out / ".cosim-run.json").read_text())["files"]
    assert set(listed) == {"comparison.csv", "comparison.md", "comparison.png",
                           "comparison_versus.png"}
    assert (out / "comparison_versus.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # without --versus there is no such figure
    out2 = tmp_path / "out2"
    assert cli("compare", a, "--show", "mid:Q", "--out", out2)[0] == 0
    assert not (out2 / "comparison_versus.png").exists()


def test_versus_needs_one_value_per_scenario_and_a_label():
    assert parse_versus("resection [%]=0,30,50", 3) == ("resection [%]", [0.0, 30.0, 50.0])
    for bad in ("0,30", "=0,30", "r=0,x", "r=0,30,50"):
        with pytest.raises(InputError) as err:
            parse_versus(bad, 2)
        assert err.value.key == "--versus"


def test_bad_measured_data_is_refused_before_any_run(tmp_path, cli):
    a, b = _two(tmp_path)
    out = tmp_path / "out"
    bad = tmp_path / "bad.csv"
    bad.write_text("quantity,x\nmid:Q,1\n")
    code, err = cli("compare", a, b, "--show", *SHOW, "--out", out, "--versus", "s=1,2",
                    "--measured", bad)
    assert code == 2 and "change_percent" in err and "bad.csv" in err and "running" not in err
    bad = _measured(tmp_path / "bad2.csv", [["mid:Q", "one", "3", "", "s"]])
    code, err = cli("compare", a, b, "--show", *SHOW, "--out", out, "--versus", "s=1,2",
                    "--measured", bad)
    assert code == 2 and "line 2" in err and "one" in err
    code, err = cli("compare", a, b, "--show", *SHOW, "--out", out, "--measured", bad)
    assert code == 2 and "--versus" in err
    assert not out.exists() or not any(out.iterdir())


def test_measured_rows_of_quantities_not_shown_are_skipped(tmp_path):
    data = _measured(tmp_path / "m.csv", [["mid:Q", "1", "-20", "4", "s"],
                                          ["x.P", "1", "3", "", "t"]])
    rows = read_measured(data, ["mid:Q"])
    assert rows == [{"quantity": "mid:Q", "x": 1.0, "change": -20.0, "sd": 4.0, "label": "s"}]
    assert np.isfinite(rows[0]["change"])


def test_a_short_row_or_no_rows_is_one_message(tmp_path):
    short = tmp_path / "short.csv"
    short.write_text("quantity,x,change_percent,sd_percent,label\nliver.P_pv,80\n")
    with pytest.raises(InputError, match="line 2: x, change_percent and sd_percent must be numbers"):
        read_measured(short, ["liver.P_pv"])
    empty = tmp_path / "empty.csv"
    empty.write_text("quantity,x,change_percent,sd_percent,label\n")
    with pytest.raises(InputError, match="has no rows"):
        read_measured(empty, ["liver.P_pv"])


def test_measured_data_of_no_shown_quantity_is_refused(tmp_path):
    data = _measured(tmp_path / "m.csv", [["liver.Ppv", "80", "40", "", "typo"]])
    with pytest.raises(InputError, match="no measured quantity is one that is shown"):
        read_measured(data, ["liver.P_pv"])
