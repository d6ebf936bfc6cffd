"""The table of end conditions in docs/scenario-format.md is the one the records make
(cosim.model.end_kinds.docs_table): a kind added, renamed or given a key shows in the docs."""

from pathlib import Path

from cosim.model import end_kinds

REPO = Path(__file__).resolve().parents[2]
HEADER = "| `type` | keys | meaning |"


def _table_in(text: str) -> str:
    lines = text.splitlines()
    start = lines.index(HEADER)
    end = start
    while end < len(lines) and lines[end].startswith("|"):
        end += 1
    return "\n".join(lines[start:end])


def test_the_docs_table_of_end_conditions_is_made_from_the_records():
    doc = (REPO / "docs" / "scenario-format.md").read_text()
    expected = end_kinds.docs_table()
    assert _table_in(doc) == expected, (
        "docs/scenario-format.md's table of end conditions is not the records'; "
        "replace it by:\n" + expected)


def test_every_scenario_kind_has_one_row_and_the_others_none():
    rows = end_kinds.docs_table().splitlines()[2:]
    names = [r.split("`")[1] for r in rows]
    assert names == [r.name for r in end_kinds.RECORDS if r.scenario]
    assert "reflection" not in names and "periodic" not in names
