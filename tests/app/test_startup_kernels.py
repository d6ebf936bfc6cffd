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


def _cca_run_code(scenario, out, *, numba_path: bool) -> str:
    restore = ("import numba.core.caching, cosim.core.jit, cosim.core.kernel_cache as k\n"
               "numba.core.caching.Cache.load_overload = k.numba_load_overload\n"
               if numba_path else "")
    return (restore + "import sys, json, cosim.cli\n"
            f"assert cosim.cli.main(['run', {str(scenario)!r}, '--out', {str(out)!r}, "
            "'--quiet', '--no-plots']) == 0\n"
            "print(json.dumps([m for m in ('numba.np.arraymath', 'scipy.linalg') "
            "if m in sys.modules]))")


def test_cached_kernels_load_without_numba_s_compiler_set_up_and_give_the_same_numbers(
        tmp_path):
    """cosim loads cached kernels without numba's compiler registries (cosim/core/
    kernel_cache.py): none of them is imported by a run, whose files are byte for byte those of
    a run that loads its kernels numba's own way (which imports them)."""
    import json
    scenario = write_short_cca(tmp_path / "cca")
    seen = {}
    for numba_path in (False, True):
        out = tmp_path / f"out_{numba_path}"
        proc = python(_cca_run_code(scenario, out, numba_path=numba_path))
        seen[numba_path] = json.loads(proc.stdout.splitlines()[-1])
    assert seen == {False: [], True: ["numba.np.arraymath", "scipy.linalg"]}
    fast, numba_own = tmp_path / "out_False", tmp_path / "out_True"
    data = sorted(p.name for p in fast.glob("*.csv"))
    assert len(data) >= 5 and data == sorted(p.name for p in numba_own.glob("*.csv"))
    for name in data:
        assert (fast / name).read_bytes() == (numba_own / name).read_bytes(), name


def test_a_kernel_compiled_after_cached_loads_gets_numba_s_whole_compiler(tmp_path):
    """After a run has loaded its kernels from the cache, a kernel that is not in the cache
    compiles with every registry (numpy's reductions, allocation through numba's runtime), a
    cached kernel called afterwards still runs, and so does a new kernel that calls it."""
    scenario = write_short_cca(tmp_path / "cca")
    code = (_cca_run_code(scenario, tmp_path / "out", numba_path=False) + "\n"
            "import math, numba, numpy as np\n"
            "from cosim.core.jit import njit\n"
            "@njit\n"
            "def total(x):\n    return np.sum(x) + math.sqrt(x[0])\n"
            "@numba.njit\n"
            "def ramp(n):\n    out = np.zeros(n)\n"
            "    for i in range(n):\n        out[i] = i\n    return out\n"
            "from cosim.numerics.kinetic import max_wave_speed\n"
            "a = np.full(4, 1e-5)\n"
            "c = max_wave_speed(a, np.zeros(4), 0, a, np.full(4, 1e8), 1060.0)\n"
            "@njit\n"
            "def twice(A, Q, K):\n    return 2.0 * max_wave_speed(A, Q, 0, A, K, 1060.0)\n"
            "print(total(np.array([4.0, 1.0])), ramp(3).tolist(), c > 0,\n"
            "      twice(a, np.zeros(4), np.full(4, 1e8)) == 2.0 * c)")
    assert python(code).stdout.splitlines()[-1] == "7.0 [0.0, 1.0, 2.0] True True"
