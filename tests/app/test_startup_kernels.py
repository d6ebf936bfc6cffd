"""The compiled kernels on a machine after its set-up: the cache check sees only this
checkout's entries, and the first run after ``python -m cosim.app.warmup`` (the set-up's step)
compiles nothing."""

import subprocess
import sys

from startup_helpers import REPO, python, write_short_cca, write_tiny

WARM = "import cosim.app.warmup as j; print(j.cache_is_warm())"


def test_an_empty_cache_is_cold(tmp_path):
    assert python(WARM, env={"NUMBA_CACHE_DIR": str(tmp_path)}).stdout.strip() == "False"


def test_the_entry_of_another_checkout_does_not_count(tmp_path):
    # numba files entries by the source folder's path: numerics_<sha1 of the path>
    code = ("import cosim.app.warmup as j, numba, pathlib\n"
            "other = pathlib.Path(numba.config.CACHE_DIR) / ('numerics_' + '0' * 40)\n"
            "other.mkdir(parents=True)\n"
            "(other / 'stepper.advance-246.py311.nbi').write_bytes(b'an index')\n"
            "print(j.cache_is_warm())")
    assert python(code, env={"NUMBA_CACHE_DIR": str(tmp_path)}).stdout.strip() == "False"


def test_the_first_runs_after_the_set_up_compile_nothing(tmp_path):
    # the set-up's step (loads from the cache if the set-up has run, else compiles now)
    subprocess.run([sys.executable, "-m", "cosim.app.warmup"], check=True, capture_output=True,
                   cwd=REPO, stdin=subprocess.DEVNULL, timeout=1200)
    assert python(WARM).stdout.strip() == "True"
    # an openBF file with its RCR as an FMU, cosim's format with the native RCR
    runs = [(write_short_cca(tmp_path / "cca"), "fmu"), (write_tiny(tmp_path / "tiny"), "native")]
    for k, (scenario, terminals) in enumerate(runs):
        code = ("import cosim.cli\n"
                f"assert cosim.cli.main(['run', {str(scenario)!r}, '--out', "
                f"{str(tmp_path / f'out{k}')!r}, '--quiet', '--no-plots', '--terminals', "
                f"{terminals!r}]) == 0")
        proc = python(code, env={"NUMBA_DEBUG_CACHE": "1"})
        assert "[cache] data loaded" in proc.stdout
        assert "saved" not in proc.stdout, (scenario.name, terminals, proc.stdout[-2000:])
