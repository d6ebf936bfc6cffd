"""`cosim compare` writes its table and figure through the output-folder rules of `cosim run`."""

import json

from cli_helpers import TINY, tiny, write_scenario

SHOW = ["radial@x2:P", "mid:Q"]


def _two(tmp_path):
    a = write_scenario(tmp_path / "p", TINY, "a.yaml")
    b = write_scenario(tmp_path / "p", tiny(**{"vessels.E": "600 kPa"}), "b.yaml")
    return a, b


def test_compare_writes_its_files_and_lists_them(tmp_path, cli):
    a, b = _two(tmp_path)
    out = tmp_path / "out"
    code, err = cli("compare", a, b, "--show", *SHOW, "--out", out)
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    assert names == {"comparison.csv", "comparison.md", "comparison.png", ".cosim-run.json"}
    listed = json.loads((out / ".cosim-run.json").read_text())["files"]
    assert set(listed) == {"comparison.csv", "comparison.md", "comparison.png"}
    table = (out / "comparison.md").read_text()
    assert "| radial@x2:P [mmHg] |" in table and "%" in table
    # a second comparison replaces cosim's own files
    assert cli("compare", a, "--show", "mid:Q", "--out", out)[0] == 0
    assert "radial@x2:P" not in (out / "comparison.md").read_text()


def test_compare_refuses_a_folder_with_the_users_files_before_running(tmp_path, cli):
    a, b = _two(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    code, err = cli("compare", a, b, "--show", *SHOW, "--out", out)
    assert code == 2 and "notes.txt" in err and "--force" in err
    assert "running" not in err                         # refused before the first scenario
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    code, err = cli("compare", a, b, "--show", *SHOW, "--out", out, "--force")
    assert code == 0 and (out / "notes.txt").read_text() == "mine"
    assert (out / "comparison.md").exists()


def test_compare_never_overwrites_a_users_file_of_its_name(tmp_path, cli):
    a, _ = _two(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "comparison.md").write_text("my table")
    code, err = cli("compare", a, "--show", "mid:Q", "--out", out, "--force")
    assert code == 2 and "comparison.md" in err
    assert (out / "comparison.md").read_text() == "my table"


def test_compare_into_a_scenarios_own_folder_is_refused(tmp_path, cli):
    a, b = _two(tmp_path)
    code, err = cli("compare", a, b, "--show", *SHOW, "--out", tmp_path / "p")
    assert code == 2 and "own folder" in err


def test_an_unknown_quantity_names_what_there_is(tmp_path, cli):
    a, _ = _two(tmp_path)
    code, err = cli("compare", a, "--show", "radial@x2:Z", "--out", tmp_path / "out")
    assert code == 2 and "--show" in err and "P|Q|A|u" in err
    assert not (tmp_path / "out" / "comparison.md").exists()


def test_a_quantity_no_scenario_has_is_refused_before_any_run(tmp_path, cli):
    a, b = _two(tmp_path)
    code, err = cli("compare", a, b, "--show", "mid:Q", "ulnar@x2:P", "--out", tmp_path / "out")
    assert code == 2 and "ulnar@x2:P" in err and "radial@x2" in err
    assert "running" not in err


def test_a_variable_the_liver_lacks_is_refused_before_any_run(tmp_path, cli):
    from cli_helpers import REPO
    liver = REPO / "scenarios" / "paper_abdominal_aorta_liver.yaml"
    code, err = cli("compare", liver, "--show", "liver.Q_portal", "--out", tmp_path / "out")
    assert code == 2 and "Q_portal" in err and "Q_pv" in err and "running" not in err
