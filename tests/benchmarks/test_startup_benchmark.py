"""The pieces of ``benchmarks.startup`` (its figures are printed by ``cosim benchmark``,
not checked here): the import-time reader and the process timer."""

import pytest

from benchmarks.startup import best_process, import_seconds


def test_the_import_time_of_a_module_and_of_all_imports():
    # two processes: each figure on its own (the machine may be shared)
    assert 0 < import_seconds(["-c", "import cosim.cli"], "cosim.cli") < 5
    assert 0 < import_seconds(["-c", "import cosim.cli"]) < 5


def test_a_module_that_is_not_imported_is_an_error():
    with pytest.raises(RuntimeError, match="matplotlib not in the import times"):
        import_seconds(["-c", "import cosim.cli"], "matplotlib")


def test_a_failing_process_is_an_error_not_a_figure():
    with pytest.raises(RuntimeError, match="exited 3"):
        best_process(["-c", "import sys; sys.exit(3)"], 1)
    wall, cpu = best_process(["-c", "pass"], 1)
    assert 0 < wall < 10 and 0 <= cpu < 10
