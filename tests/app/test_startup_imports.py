"""What a ``cosim`` process imports: nothing heavy for the command line itself, no plotting,
no unit library and no FMU build for an openBF run without plots; one OpenBLAS thread."""

import json

from startup_helpers import HEAVY, loaded, python, write_short_cca


def _modules(code: str, watch, **env) -> list[str]:
    return json.loads(python(code + "\n" + loaded(watch), env=env).stdout.splitlines()[-1])


def test_import_cosim_cli_imports_no_heavy_library():
    assert _modules("import cosim.cli", HEAVY) == []


def test_the_help_of_cosim_run_imports_no_heavy_library():
    code = ("import contextlib, io, cosim.cli\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n        cosim.cli.main(['run', '--help'])\n"
            "    except SystemExit:\n        pass")
    assert _modules(code, HEAVY) == []


def test_an_openbf_run_without_plots_imports_no_plotting_no_units_no_schema_no_fmu_build(
        tmp_path):
    scenario = write_short_cca(tmp_path / "cca")
    out = tmp_path / "out"
    code = ("import cosim.cli\n"
            f"assert cosim.cli.main(['run', {str(scenario)!r}, '--out', {str(out)!r}, "
            "'--quiet', '--no-plots']) == 0")
    watch = ("matplotlib", "pint", "casadi", "cosim.lumped.build", "pydantic", "cosim.io.schema",
             "scipy.sparse", "fmpy", "numba")
    # the FMU terminal (fmpy) and the kernels (numba) are used; the rest is not needed (an
    # openBF file has no schema of cosim's format, a small network's warm start is dense)
    assert _modules(code, watch) == ["fmpy", "numba"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["terminals"] == "fmu"
    assert not (out / "waveforms.png").exists()


def test_the_command_line_runs_numpy_with_one_blas_thread():
    code = ("import os, cosim.cli, numpy\n"
            "print(os.environ['OPENBLAS_NUM_THREADS'], len(os.listdir('/proc/self/task')))")
    value, threads = python(code, env={"OPENBLAS_NUM_THREADS": None}).stdout.split()
    assert value == "1" and threads == "1"      # OpenBLAS started no worker thread
    # a value the user set is kept
    code = "import os, cosim.cli; print(os.environ['OPENBLAS_NUM_THREADS'])"
    assert python(code, env={"OPENBLAS_NUM_THREADS": "2"}).stdout.strip() == "2"
