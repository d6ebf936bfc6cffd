"""The ``cosim`` command.

    cosim run SCENARIO --out DIR      run a scenario file, write waveforms, summary and plots
    cosim build-fmus [--out DIR]      build the 0-D organ-model FMUs from modelica/
    cosim benchmark [--quick]         print speed figures, one per line: 'name: value unit'
    cosim calibrate COHORT --out DIR  the paper's Algorithms 1-3 over a cohort (resumable)

User errors (bad input) and numerical failures print one message, no traceback, and exit with
status 2 and 1 respectively.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from cosim import __version__
from cosim.errors import CosimError, InputError, NumericalError

REPO = Path(__file__).resolve().parent.parent


def _progress(info: dict):
    period = info.get("period")
    cyc = f", cycle {info['t'] / period:.2f}" if period else ""
    change = info.get("change")
    ch = f", cycle-to-cycle change {change:.2e}" if change is not None else ""
    print(f"  t = {info['t']:.4f} s{cyc}{ch}  ({info['steps']} steps, {info['wall']:.1f} s)",
          file=sys.stderr, flush=True)


def cmd_run(args) -> int:
    from cosim import scenario as sc
    from cosim.results import write_result
    from cosim.run import run

    scen = sc.load(args.scenario)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("the output folder is a file", source=str(out), key="--out",
                         allowed="a folder (created if missing)")
    with _located(scen):
        solver = scen.solver()
        probes = scen.probes()
    if not args.quiet:
        net = scen.network
        for note in scen.notes:
            print(f"note: {note}", file=sys.stderr)
        print(f"cosim {__version__}: {scen.name}: {len(net.vessels)} vessel(s), "
              f"{len(net.junctions)} junction(s), {int(solver.off[-1])} cells, order "
              f"{solver.order}, dt = {solver.dt:.3g} s", file=sys.stderr)
    extra = {"scenario": str(scen.path), "scenario_name": scen.name,
             "initial_state": scen.initial_state, "notes": scen.notes}
    try:
        with _located(scen):
            result = run(solver, probes=probes, stop=scen.stop,
                         sample_interval=scen.sample_interval, period=scen.period,
                         progress=None if args.quiet else _progress, progress_every=2.0)
    except NumericalError as err:
        partial = getattr(err, "partial", None)
        if partial is not None:
            _write(write_result, partial, out, plots=False, extra_summary=extra)
            print(f"cosim: the samples recorded until the failure are in {out}/", file=sys.stderr)
        raise
    written = _write(write_result, result, out, plots=scen.plots, extra_summary=extra)
    if not args.quiet:
        print(f"{result.stop.reason}; wall time {result.wall_time:.2f} s", file=sys.stderr)
        print(f"wrote {len(written)} files to {out}/", file=sys.stderr)
    return 0


def _write(writer, result, out: Path, **kw):
    try:
        return writer(result, out, **kw)
    except OSError as err:
        raise InputError(f"cannot write the results: {err.strerror or err}", source=str(out),
                         key="--out", allowed="a writable folder") from None


@contextlib.contextmanager
def _located(scen):
    """Name the scenario file in input errors raised below the scenario layer."""
    try:
        yield
    except InputError as err:
        if err.source:
            raise
        raise InputError(str(err), source=str(scen.path)) from None


def cmd_build_fmus(args) -> int:
    try:
        from cosim.lumped.build import build_fmus
    except ImportError as err:
        raise InputError(f"the FMU build is not available in this installation ({err})") from None
    try:
        from cosim.lumped.errors import BuildError
    except ImportError:  # pragma: no cover
        BuildError = ()  # noqa: N806
    try:
        paths = build_fmus(Path(args.out))
    except BuildError as err:  # type: ignore[misc]
        raise InputError(str(err)) from None
    print(f"built {len(paths)} FMUs in {args.out}/", file=sys.stderr)
    return 0


def cmd_benchmark(args) -> int:
    from cosim.benchmark import main as bench
    return bench(quick=args.quick)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="cosim", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"cosim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run a scenario file")
    p.add_argument("scenario", help="scenario file (YAML)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress on the terminal")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("build-fmus", help="build the organ-model FMUs from modelica/")
    p.add_argument("--out", default=str(REPO / "fmus"), help="output folder (default: fmus/)")
    p.set_defaults(func=cmd_build_fmus)
    from cosim.clinical.cli import add_parser as add_calibrate
    add_calibrate(sub)
    p = sub.add_parser("benchmark", help="print speed figures")
    p.add_argument("--quick", action="store_true", help="fewer repetitions")
    p.set_defaults(func=cmd_benchmark)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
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
    sys.exit(main())
