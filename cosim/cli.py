"""The ``cosim`` command.

    cosim run SCENARIO --out DIR      run a scenario file, write waveforms, summary and plots
                                      (--no-plots: no waveforms.png)
    cosim build-fmus [--out DIR]      build the 0-D organ-model FMUs from modelica/
    cosim compare SCENARIO... --out DIR --show QUANTITY...   scenarios side by side
    cosim benchmark [--quick]         print speed figures, one per line: 'name: value unit'
    cosim calibrate COHORT --out DIR  the paper's Algorithms 1-3 over a cohort (resumable)

User errors (bad input) and numerical failures print one message, no traceback.

exit status of `cosim run` (each with DIR/summary.json, whose "status" says the same, unless
DIR itself is refused or a refused scenario would replace an earlier run's results):
  0    done (status "ok")
  1    numerical failure ("failed"; the samples until the failure are kept)
  2    input error ("input_error": scenario, option or output folder)
  3    finished without reaching the requested periodic state ("no_periodic_state")
  130  interrupted by SIGINT (Ctrl-C), 143 by SIGTERM ("interrupted"; the samples so far are kept)
"""

from __future__ import annotations

import os

# numpy's OpenBLAS keeps a worker thread per core that spin-waits after every BLAS call; cosim's
# hot loop is compiled code without BLAS and a cohort already runs a process per core: one BLAS
# thread, set before numpy is first imported (inherited by worker processes; a value the user
# set wins)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from cosim.core.version import __version__  # noqa: E402
from cosim.core.errors import CosimError, InputError  # noqa: E402
from cosim.app.interrupts import Interrupted, Interrupts, signal_name  # noqa: E402
from cosim.clinical.cli import add_parser as add_calibrate  # noqa: E402
from cosim.core import resources  # noqa: E402
from cosim.lumped.errors import BuildError  # noqa: E402


OUTPUT_RULE = """\
output folder: DIR is created if missing; cosim writes only its own files there (listed in
DIR/.cosim-run.json) and replaces only those; a DIR holding anything else is refused before the
run unless --force, which keeps those files. The scenario's own folder is never a valid DIR."""


def _progress(info: dict):
    period = info.get("period")
    cyc = f", cycle {info['t'] / period:.2f}" if period else ""
    change = info.get("change")
    ch = f", cycle-to-cycle change {change:.2e}" if change is not None else ""
    print(f"  t = {info['t']:.4f} s{cyc}{ch}  ({info['steps']} steps, {info['wall']:.1f} s)",
          file=sys.stderr, flush=True)


def cmd_run(args) -> int:
    """`cosim run`: :func:`cosim.app.run_scenario.run_scenario` with the signals installed and
    its outcome printed."""
    interrupts = Interrupts()

    def say(msg: str):
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    def tell(msg: str):
        print(msg, file=sys.stderr, flush=True)

    def summary_line(outcome):
        """How the run ended, printed once the data files are in place (before the plot)."""
        result = outcome.result
        say(f"{result.stop.reason}; wall time {result.wall_time:.2f} s")
        for w in outcome.result_warnings:
            tell(f"cosim: warning: {w}")

    with interrupts.installed():
        from cosim.app.run_scenario import run_scenario   # (function-level: start-up)
        outcome = run_scenario(args.scenario, args.out, threads=args.threads,
                               terminals=args.terminals, plots=not args.no_plots,
                               force=args.force, limits=not args.no_limits,
                               progress=None if args.quiet else _progress, say=say, tell=tell,
                               interrupts=interrupts, written=summary_line)
    given, code = outcome.folder, outcome.exit_code
    if outcome.interrupted_during in ("writing the results", "drawing waveforms.png"):
        print(f"cosim: interrupted by {signal_name(code - 128)} while "
              f"{outcome.interrupted_during}; the data files are in {given}/ (exit {code})",
              file=sys.stderr)
        return code
    if outcome.interrupted_during == "the run":
        print(f"cosim: {outcome.stop_reason}; the samples so far are in {given}/ "
              f"(exit {code})", file=sys.stderr)
        return code
    if outcome.interrupted_during == "the start":
        return code
    result = outcome.result
    say(f"wrote {len(outcome.files)} files to {given}/")
    if code == 3:
        print(f"cosim: {result.stop.reason}: the last cycle is not periodic to the requested "
              "tolerance (exit 3)", file=sys.stderr)
    return code


def cmd_build_fmus(args) -> int:
    try:
        # lazy, and guarded: the FMU build needs casadi, an optional dependency
        from cosim.lumped.build import build_fmus
    except ImportError as err:
        raise InputError(f"the FMU build is not available in this installation ({err})") from None
    out = Path(args.out) if args.out else resources.fmu_build_folder()
    if out.exists() and not out.is_dir():
        raise InputError("the output folder is a file", source=str(out), key="--out",
                         allowed="a folder (created if missing)")
    try:
        paths = build_fmus(out)
    except BuildError as err:
        raise InputError(str(err)) from None
    except OSError as err:
        raise InputError(f"cannot write the FMUs: {err.strerror or err}",
                         source=err.filename or str(out), key="--out",
                         allowed="a folder you can write to") from None
    print(f"built {len(paths)} FMUs in {out}/", file=sys.stderr)
    return 0


def cmd_compare(args) -> int:
    # lazy: keeps cosim --help free of numpy and the kernels (tests/app/test_startup_imports.py)
    from cosim.app.compare import compare
    written = compare([Path(p) for p in args.scenarios], args.show, args.out,
                      progress=None if args.quiet else
                      (lambda m: print(m, file=sys.stderr, flush=True)), force=args.force,
                      versus=args.versus, measured=args.measured)
    if not args.quiet:
        print(f"wrote {len(written)} files to {args.out}/", file=sys.stderr)
    return 0


def cmd_benchmark(args) -> int:
    """``python -m benchmarks`` of the source checkout: the benchmarks are not part of the package."""
    import subprocess
    checkout = resources.source_checkout()
    if checkout is None or not (checkout / "benchmarks" / "__main__.py").is_file():
        raise InputError("the benchmarks ship with cosim's source checkout, not with an installed "
                         "package: run `make bench` (or `python -m benchmarks`) in a checkout")
    return subprocess.call([sys.executable, "-m", "benchmarks"] + (["--quick"] if args.quick else []),
                           cwd=checkout)


_EXIT_HELP = __doc__[__doc__.index("exit status"):].rstrip()


def _threads_arg(text: str):
    if text == "auto":
        return text
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'auto' or a number of threads, got {text!r}")
    if n < 1:
        raise argparse.ArgumentTypeError(f"the number of threads must be at least 1, got {n}")
    return n


def entry():
    """The ``cosim`` command (console script): :func:`main`, and for ``cosim run`` an exit
    without the interpreter's teardown once every file is written. The terminal may go away
    mid-run (``cosim run ... 2>&1 | head``): what is printed after that is dropped, the run
    and its files are not (:class:`_Terminal`; progress and messages go to stderr, and only
    ``cosim benchmark`` writes its product, the figures, to stdout)."""
    sys.stderr = _Terminal(sys.stderr)
    sys.exit(main(fast_exit=True))


class _Terminal:
    """A text stream (the terminal's stderr) whose reader may close it: once a write or a flush
    meets a broken pipe, the stream's file descriptor is pointed at the null device, so that
    this and every later line (and the interpreter's last flush) are dropped instead of
    raising ``BrokenPipeError`` out of a progress report and killing a run whose results are
    not yet written. Everything else is the wrapped stream's."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._reader_gone()
            return len(text)

    def flush(self):
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._reader_gone()

    def _reader_gone(self):
        try:
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, self._stream.fileno())
            os.close(null)
        except (OSError, ValueError):      # no file descriptor (an in-memory stream)
            pass
        try:
            self._stream.flush()            # the buffered rest, into the null device
        except (BrokenPipeError, ValueError):
            pass

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _exit_at_once(code: int):
    """End the process now: run the exit handlers (FMU instances freed, their extracted files
    removed: ``weakref.finalize``), flush the terminal, and skip the interpreter's teardown
    (freeing numba's and LLVM's state object by object: about half a second, longer than
    a small run's whole start-up)."""
    import atexit
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


class _OptionError(Exception):
    """A command line argparse refuses (its message, with the program name)."""


class _Parser(argparse.ArgumentParser):
    """argparse's parser, but an option error is raised (not a bare exit), so that ``cosim
    run`` can leave the ``summary.json`` of a refused run in its ``--out`` folder."""

    def error(self, message):
        self.print_usage(sys.stderr)
        raise _OptionError(f"{self.prog}: error: {message}")


def _refused_options_summary(argv: list[str], message: str):
    """``DIR/summary.json`` (status ``input_error``, exit 2) of a ``cosim run`` whose options
    were refused, if ``--out DIR`` can be read from the command line and ``DIR`` is a valid
    output folder (the rules of a refused scenario: an earlier run's results are kept)."""
    if not argv or argv[0] != "run":
        return
    p = _Parser(prog="cosim run", add_help=False)
    p.add_argument("scenario", nargs="?")
    p.add_argument("--out")
    p.add_argument("--force", action="store_true")
    try:
        known, _ = p.parse_known_args(argv[1:])
    except _OptionError:
        return
    if not known.out:
        return
    # lazy: only a run that stops early writes this; keeps cosim --help free of numpy and the
    # kernels (tests/app/test_startup_imports.py)
    from cosim.io.output_folder import OutputFolder
    from cosim.io.results import write_summary_only
    from cosim.solve.run_loop import _versions
    scenario = Path(known.scenario) if known.scenario else None
    try:
        folder = OutputFolder.prepare(known.out, scenario=scenario, force=known.force)
        if folder.earlier_results:
            print(f"cosim: the results of the earlier run in {folder.given} are kept "
                  "(no summary.json for this refused run)", file=sys.stderr)
            return
        write_summary_only(folder, {"status": "input_error", "error": message, "exit_code": 2,
                                    "stop_reason": "input error", "versions": _versions(),
                                    "scenario": known.scenario})
    except (InputError, OSError) as err:
        print(f"cosim: no summary.json written: {err}", file=sys.stderr)


def main(argv=None, *, fast_exit: bool = False) -> int:
    """The command line; ``fast_exit`` (the console script only): ``cosim run`` ends the
    process itself when done (:func:`_exit_at_once`)."""
    parser = _Parser(prog="cosim", description=__doc__.split("\n\n")[0], epilog=_EXIT_HELP,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"cosim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run a scenario file", epilog=OUTPUT_RULE + "\n\n" + _EXIT_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario", help="scenario file (YAML): cosim's format or an openBF file")
    p.add_argument("--out", required=True, help="output folder (see below)")
    p.add_argument("--force", action="store_true",
                   help="run into a folder that holds files cosim did not write (they are kept)")
    p.add_argument("--no-limits", action="store_true",
                   help="run even if the estimated cost (cells x steps) or memory passes the "
                        "limits (cosim/io/limits.py)")
    p.add_argument("--quiet", action="store_true", help="no progress on the terminal")
    p.add_argument("--no-plots", action="store_true",
                   help="no waveforms.png (the data files only; same as output.plots: false in "
                        "the scenario); the plot is drawn after the data files are written")
    p.add_argument("--threads", type=_threads_arg, default=None, metavar="N|auto",
                   help="threads a step runs on (vessel blocks in parallel); default: the "
                        "scenario's numerics.threads (auto: one per 2,000 cells, on idle cores)")
    p.add_argument("--terminals", choices=["fmu", "native"], default=None,
                   help="RCR and resistance ends as cosim's FMUs (default) or native; "
                        "default: the scenario's numerics.terminals")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("compare", help="run scenarios and compare them (table and figure)")
    p.add_argument("scenarios", nargs="+", help="scenario files")
    p.add_argument("--out", required=True, help="output folder (the rules of cosim run)")
    p.add_argument("--force", action="store_true",
                   help="write into a folder that holds files cosim did not write (kept)")
    p.add_argument("--show", nargs="+", required=True,
                   help="quantities: <vessel>@x<0-4>:P|Q|A|u or <component>.<variable>")
    p.add_argument("--versus", default=None, metavar="LABEL=V1,V2,...",
                   help="one value per scenario: also draw each mean against it "
                        "(comparison_versus.png)")
    p.add_argument("--measured", default=None, metavar="CSV",
                   help="measured relative changes to draw with --versus (columns quantity, "
                        "x, change_percent, sd_percent, label)")
    p.add_argument("--quiet", action="store_true", help="no progress on the terminal")
    p.set_defaults(func=cmd_compare)
    p = sub.add_parser("build-fmus", help="build the organ-model FMUs from modelica/")
    p.add_argument("--out", default=None,
                   help="output folder (default: fmus/ of a source checkout; an installed "
                        "package needs --out)")
    p.set_defaults(func=cmd_build_fmus)
    add_calibrate(sub)
    p = sub.add_parser("benchmark", help="print speed figures")
    p.add_argument("--quick", action="store_true", help="fewer repetitions")
    p.set_defaults(func=cmd_benchmark)
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = parser.parse_args(argv)
    except _OptionError as err:
        print(err, file=sys.stderr)
        _refused_options_summary(argv, str(err))
        raise SystemExit(2) from None      # as argparse exits
    if fast_exit and args.command == "run":
        _exit_at_once(_command(args))
    return _command(args)


def _command(args) -> int:
    """Run the chosen command; user errors and numerical failures as one message."""
    try:
        return args.func(args)
    except Interrupted as err:
        print(f"cosim: {err}", file=sys.stderr)
        return err.exit_code
    except InputError as err:
        print(f"cosim: error: {err}", file=sys.stderr)
        return 2
    except CosimError as err:
        print(f"cosim: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("cosim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    entry()
