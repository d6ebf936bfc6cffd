"""The pieces of ``benchmarks.startup`` (its figures are printed by ``cosim benchmark``,
not checked here): the import-time reader, the process timer and the kernels' load timer."""

import pytest

from benchmarks.startup import best_process, import_seconds, kernels_of_run
from startup_helpers import write_tiny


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


def test_the_kernels_a_run_loads_are_counted_and_timed(tmp_path):
    scenario = write_tiny(tmp_path / "proj")
    n, took = kernels_of_run(["run", str(scenario), "--out", str(tmp_path / "out"), "--quiet",
                              "--no-plots"], 1)
    assert n >= 3 and 0 < took < 60           # at least the stepper, sampling, the CSV numbers
    with pytest.raises(RuntimeError, match="exited 2"):
        kernels_of_run(["run", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "o")], 0)
