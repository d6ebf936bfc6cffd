"""Run a scenario file into an output folder: what `cosim run` does, callable from Python.

    outcome = run_scenario("scenarios/single_artery_cca.yaml", "out/cca")
    outcome.status, outcome.exit_code, outcome.files

The steps, in order: check the output folder (:class:`cosim.io.output_folder.OutputFolder`:
cosim writes only its own files there), read the scenario (cosim's format or an openBF file:
:class:`cosim.io.scenario_protocol.Scenario`), check it (output names, terminal FMUs, the
plausibility warnings, the cost and memory limits), compile the kernels if this machine has
not yet, build the solver, run it with the histories streamed to the folder
(:class:`cosim.io.results.HistoryStream`), then write the data files and ``summary.json``,
draw ``waveforms.png``, and warn about pressures, areas and velocities far outside physiology
(:func:`cosim.io.limits.result_warnings`). The folder then always holds one run's files and a
``summary.json`` whose ``status`` and ``exit_code`` say how the run ended (the exceptions are
the README's: the folder itself refused, or a refused scenario that would replace the results
of an earlier run).

Errors are raised after the summary is written: :class:`~cosim.core.errors.InputError` (bad
scenario, option or folder; exit 2 of `cosim run`) and :class:`~cosim.core.errors.
NumericalError` (a numerical failure naming vessel, position and time; the samples until then
are written). A stop (``should_stop``, or a signal noted by an installed :class:`cosim.app.
interrupts.Interrupts`) is not an error: the outcome says ``interrupted`` and where.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from cosim.app.interrupts import Interrupted, Interrupts, signal_name
from cosim.app.progress import heartbeat
from cosim.core.errors import InputError, NumericalError
from cosim.core.version import __version__
from cosim.io.output_folder import OutputFolder

EXIT = {"ok": 0, "failed": 1, "input_error": 2, "no_periodic_state": 3}
"""Exit status of `cosim run` per status of a run (interrupted: 128 + the signal's number)."""

Say = Callable[[str], None]


@dataclass
class RunOutcome:
    """How a run into a folder ended.

    ``status``: ``ok``, ``no_periodic_state`` or ``interrupted`` (failures raise);
    ``exit_code``: that of `cosim run` (0, 3, 130, 143); ``folder``: the output folder as given;
    ``files``: the paths written; ``summary``: ``summary.json`` as written (``{}`` if none);
    ``stop_reason``: why the run stopped; ``interrupted_during``: for an interrupted run,
    ``"the run"``, ``"the start"`` (before the first step), ``"writing the results"`` or
    ``"drawing waveforms.png"``; ``warnings``: every plausibility warning (before and after
    the run); ``result``: the :class:`cosim.solve.run_loop.RunResult` (None if stopped before
    the run); ``wall_time_s``: the whole call."""

    status: str
    exit_code: int
    folder: str
    files: list[Path] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    stop_reason: str = ""
    interrupted_during: str | None = None
    warnings: list[str] = field(default_factory=list)
    result_warnings: list[str] = field(default_factory=list)
    result: object = None
    wall_time_s: float = 0.0


def run_scenario(path: str | Path, out: str | Path, *, threads: int | str | None = None,
                 terminals: str | None = None, plots: bool = True, force: bool = False,
                 limits: bool = True, progress: Callable[[dict], None] | None = None,
                 progress_every: float = 2.0, should_stop: Callable[[], str | None] | None = None,
                 say: Say | None = None, tell: Say | None = None,
                 interrupts: Interrupts | None = None,
                 written: Callable[[RunOutcome], None] | None = None) -> RunOutcome:
    """Run the scenario file ``path`` into the folder ``out`` (the module doc).

    ``threads`` (a number or ``"auto"``) and ``terminals`` (``"fmu"``, ``"native"``) override
    the scenario's ``numerics``; ``plots=False`` draws no ``waveforms.png`` (the scenario's
    ``output.plots: false`` too); ``force`` runs into a folder that holds files cosim did not
    write (they are kept); ``limits=False`` lifts the cost and memory limits. ``progress(info)``
    is called about every ``progress_every`` seconds of the run (``info``: ``t`` [s], ``wall``
    [s], ``period`` [s], ``change``, ``steps``, ``done``). ``should_stop()``: asked between
    pieces of the run and before each FMU starts; a non-empty answer (e.g. ``"SIGINT"``) stops
    the run, which keeps its samples (exit code 130 whatever the answer says: only a signal that
    ``interrupts`` received gives 128 + its number). ``say(line)``: progress lines (reading, compiling,
    building; none by default); ``tell(line)``: the lines `cosim run` always prints (warnings,
    where the kept files are; none by default: they are in the outcome and the summary).
    ``interrupts``: the command's installed signal handler (`cosim run`); a signal it notes
    stops the run as ``should_stop`` does. ``written(outcome)``: called once the data files
    and ``summary.json`` of a run that ended are in place, before ``waveforms.png`` is drawn
    (`cosim run` prints its summary line there); ``outcome.files`` are the data files."""
    say = say or _silent
    tell = tell or _silent
    interrupts = interrupts or Interrupts()         # (not installed: notes nothing)
    wall0 = time.perf_counter()
    scenario = Path(path)
    with interrupts.deferred(raise_pending=False):     # a signal now is seen just below
        folder = OutputFolder.prepare(out, scenario=scenario, force=force)
    extra = {"scenario": str(scenario)}
    solvers: list = []

    def stopped() -> str | None:
        return interrupts.pending() or (should_stop() if should_stop is not None else None)

    def before_start(status: str, err: Exception, code: int) -> RunOutcome:
        """``summary.json`` of a run stopped before its first step (the README's cases)."""
        with interrupts.deferred(raise_pending=False):
            # lazy: numpy and the kernels, once a run needs them (tests/app/test_startup_imports.py)
            from cosim.io.results import write_summary_only
            from cosim.solve.run_loop import _versions
        summary = {"status": status, "error": str(err), "exit_code": code,
                   "stop_reason": str(err) if status == "interrupted" else status.replace("_", " "),
                   "wall_time_s": time.perf_counter() - wall0, "versions": _versions(), **extra}
        outcome = RunOutcome(status, code, folder.given, stop_reason=summary["stop_reason"],
                             interrupted_during="the start" if status == "interrupted" else None,
                             warnings=list(extra.get("warnings", [])),
                             wall_time_s=summary["wall_time_s"])
        if getattr(err, "key", None) == "--out":     # the folder itself was refused
            return outcome
        if status == "input_error" and folder.earlier_results:
            # a typo in the scenario must not cost the results of the last good run
            tell(f"cosim: the results of the earlier run in {folder.given} are kept "
                 "(no summary.json for this refused run)")
            return outcome
        try:
            with interrupts.deferred(raise_pending=False):
                outcome.files = write_summary_only(folder, summary)
            outcome.summary = summary
        except (InputError, OSError) as werr:
            tell(f"cosim: no summary.json written: {werr}")
        return outcome

    try:
        # one try from the first line to the run's: a signal at any point before the first
        # step (however slow a load is on a busy machine) is an interrupt with its summary
        try:
            say(f"cosim {__version__}: {scenario}")
            if interrupts.signum is not None:
                raise Interrupted(interrupts.signum)
            scen, solver, probes = _prepare(scenario, folder, say, tell, extra,
                                            threads=threads, terminals=terminals,
                                            limits=limits)
            solvers.append(solver)
            # lazy: numpy and the kernels, once a run needs them (tests/app/test_startup_imports.py)
            from cosim.io.results import HistoryStream
            from cosim.solve.run_loop import run
            t_prepared = time.perf_counter()
            stream = HistoryStream(folder)   # histories to disk as the run goes: a stop writes fast
            with interrupts.deferred(), scen.located():
                result = run(solver, probes=probes, stop=scen.stop,
                             sample_interval=scen.sample_interval, period=scen.period,
                             progress=progress, progress_every=progress_every,
                             should_stop=stopped, spill_dir=folder.path, recorded=stream)
        except InputError as err:     # the scenario, or refused when the run starts (an FMU's
            folder.discard_temporaries()          # instantiation, a parameter it rejects)
            before_start("input_error", err, 2)
            raise
        except NumericalError as err:     # e.g. a fixed dt above the CFL limit at the start
            partial = getattr(err, "partial", None)
            if partial is None:
                folder.discard_temporaries()
                before_start("failed", err, 1)
                raise
            with interrupts.deferred(raise_pending=False):
                _written(_write_results, partial, folder, plots=False, stream=stream,
                         extra_summary={**extra, "exit_code": 1})
            tell(f"cosim: the samples recorded until the failure are in {folder.given}/")
            raise
        except Interrupted as err:
            folder.discard_temporaries()
            tell(f"cosim: {err} before the first step; nothing computed")
            return before_start("interrupted", err, err.exit_code)
        except BaseException:           # a bug: no temporary file of the stream stays behind
            folder.discard_temporaries()
            raise
        return _finish(result, scen, folder, stream, extra, interrupts, plots, wall0,
                       t_prepared, written, tell)
    finally:
        with interrupts.deferred(raise_pending=False):
            if solvers:         # the FMUs freed at once, their files removed in parallel
                # lazy: loaded by the run already; at the top it would load the kernels when
                # cosim.cli imports this module
                from cosim.solve.run_loop import release_components
                release_components(solvers[0])


def _silent(line: str):
    pass


def _finish(result, scen, folder, stream, extra: dict, interrupts: Interrupts, plots: bool,
            wall0: float, t_prepared: float,
            written: Callable[[RunOutcome], None] | None = None,
            tell: Say = _silent) -> RunOutcome:
    """Write the files of a run that ended (complete or interrupted) and say how it ended
    (``written``, ``tell``: as :func:`run_scenario`'s)."""
    phases = {"prepare": t_prepared - wall0, **result.extra.get("phases_wall_s", {}),
              "run": result.wall_time}
    extra["phases_wall_s"] = phases
    if result.status == "interrupted":
        code = 128 + interrupts.signum if interrupts.signum is not None else 130
    else:
        code = EXIT[result.status]
    after = []
    if result.status in ("ok", "no_periodic_state"):     # pressures, areas, velocities
        from cosim.io.limits import result_warnings   # lazy: numpy, once a run needs it
        # a signal meanwhile is noted: the results are written, then marked interrupted
        with interrupts.deferred(raise_pending=False):
            after = result_warnings(result)
        extra["warnings"] = extra.get("warnings", []) + after
    draw = scen.plots and plots and result.status != "interrupted"
    outcome = RunOutcome(result.status, code, folder.given, stop_reason=result.stop.reason,
                         interrupted_during="the run" if result.status == "interrupted" else None,
                         warnings=list(extra.get("warnings", [])), result_warnings=after,
                         result=result)

    def data_written(files: list[Path]):
        if written is not None:
            outcome.files = list(files)
            outcome.summary = _read_summary(folder)
            written(outcome)

    try:
        outcome.files = _written(_write_results, result, folder, interrupts=interrupts,
                                 plots=draw, stream=stream, data_written=data_written,
                                 plot_failed=lambda note: tell(f"cosim: warning: {note}"),
                                 extra_summary={**extra, "exit_code": code})
    except Interrupted as err:      # while writing or drawing: the data files are kept
        outcome.status, outcome.exit_code = "interrupted", err.exit_code
        outcome.interrupted_during = err.during
        outcome.files = [folder.path / n for n in folder.earlier_results]   # (its own now)
    outcome.summary = _read_summary(folder)
    outcome.stop_reason = outcome.summary.get("stop_reason", outcome.stop_reason)
    outcome.wall_time_s = time.perf_counter() - wall0
    return outcome


def _read_summary(folder) -> dict:
    try:
        return json.loads((folder.path / "summary.json").read_text())
    except (OSError, ValueError):
        return {}


def _write_results(result, folder, *, interrupts: Interrupts | None = None, plots: bool,
                   data_written: Callable[[list[Path]], None] | None = None,
                   plot_failed: Callable[[str], None] | None = None, **kw):
    """The data files and summary.json (a signal meanwhile waits), ``data_written(files)``,
    then waveforms.png, which a signal stops at once. A plot that fails (a full disk, a
    drawing error) fails neither the run nor its files: summary.json gets ``plot_error`` and
    ``plot_failed(note)`` is called. A signal after the run ended (while
    writing or drawing) is honoured too: summary.json then says ``interrupted`` and
    :class:`Interrupted` is raised (its ``during`` says what was being done); the data files
    stay."""
    # lazy: numpy and the kernels, once a run needs them (tests/app/test_startup_imports.py)
    from cosim.io.results import amend_summary, write_plot, write_result
    interrupts = interrupts or Interrupts()
    with interrupts.deferred(raise_pending=False):
        written = write_result(result, folder, plots=False, **kw)
    if result.status == "interrupted":
        return written
    what = "writing the results"
    try:
        if interrupts.signum is not None:
            raise Interrupted(interrupts.signum)
        if data_written is not None:
            data_written(written)
        if plots and result.series.n > 1:
            what = "drawing waveforms.png"
            try:
                written += write_plot(result, folder)
            except Interrupted:
                raise
            except Exception as err:     # the data and summary stand: the run is not failed
                note = f"waveforms.png not drawn: {type(err).__name__}: {err}"
                with interrupts.deferred(raise_pending=False):
                    amend_summary(folder, {"plot_error": note})
                if plot_failed is not None:
                    plot_failed(note)
        with interrupts.deferred(raise_pending=False):
            if interrupts.signum is not None:   # arrived as the last file was committed
                raise Interrupted(interrupts.signum)
    except Interrupted as err:
        with interrupts.deferred(raise_pending=False):
            amend_summary(folder, {"status": "interrupted", "exit_code": err.exit_code,
                                   "interrupted_by": signal_name(err.signum),
                                   "stop_reason": f"{result.stop.reason}; {err} while "
                                                  f"{what}" + (" (no plot)" if plots else "")})
        err.during = what
        raise
    return written


def _written(writer, result, folder, **kw):
    """The files written, or an InputError naming the folder (a full disk, a folder removed
    during the run)."""
    try:
        return writer(result, folder, **kw)
    except OSError as err:
        raise InputError(f"cannot write the results: {err.strerror or err}", source=folder.given,
                         key="--out", allowed="a writable folder with free space") from None
    finally:
        result.series.close()


def _prepare(path: Path, folder, say: Say, tell: Say, extra: dict, *, threads, terminals,
             limits: bool):
    """Scenario, solver and probes of a run, with its checks: names in the output folder,
    warnings, the first compile, the memory and cost limits."""
    # (function-level imports: `cosim run` loads numba, pydantic, fmpy only when it needs them)
    from cosim.app import warmup
    from cosim.io import limits as lim
    from cosim.io import loader
    from cosim.io.results import run_file_names
    from cosim.model.components.library import check_terminal_fmus, terminal_names

    with heartbeat(say, f"reading {path}", every=5.0):    # a large network: minutes
        scen = loader.load(path, limits=limits)
    extra.update({"scenario_name": scen.name, "initial_state": scen.initial_state,
                  "notes": scen.notes, "warnings": list(scen.warnings)
                  + lim.flow_warnings(scen.network, scen.period, scen.format)})
    components = list(scen.components)
    if (terminals or scen.default_terminals) == "fmu":
        components += terminal_names(scen.network)
        with scen.located():          # a missing FMU is an input error: before the compile
            check_terminal_fmus(scen.network)
    folder.refuse_clashes(run_file_names([v.name for v in scen.vessels],
                                         [p.name for p in scen.probes()], components,
                                         source=str(scen.path)))
    for w in extra["warnings"]:
        tell(f"cosim: warning: {w}")
    net = scen.network
    say(f"{scen.name}: {len(net.vessels)} vessel(s), {len(net.junctions)} junction(s), "
        f"{sum(v.n_cells for v in net.vessels)} cells")
    time_key, cell_keys = scen.size_keys()
    biggest = max(range(len(scen.vessels)), key=lambda i: scen.vessels[i].n_cells)
    keys = {"limits": limits and scen.limits, "source": str(scen.path), "time_key": time_key,
            "cell_key": cell_keys[biggest]}
    # a run far too large is refused before its solver is built (seconds for a large grid)
    early = lim.rest_estimate(scen.vessels, scen.blood.rho, scen.stop, scen.sample_interval,
                              len(scen.probes()))
    if early["cell_steps"] > 1.2 * lim.MAX_CELL_STEPS:
        extra["estimate"] = early
        lim.check_cost(early, **keys)
    if not warmup.cache_is_warm():
        say(f"cosim: {warmup.COMPILE_NOTE}")
        with heartbeat(say, "compiling", every=10.0):
            took = warmup.warm_up()
        say(f"cosim: kernels compiled in {took:.1f} s")
    with scen.located(), heartbeat(say, "building the solver and its initial state",
                                   every=5.0):
        solver = scen.solver(terminals=terminals, threads=threads)
        probes = scen.probes()
    extra.update({"notes": scen.notes, "terminals": scen.terminals, "threads": solver.threads})
    for note in scen.notes:
        say(f"note: {note}")
    est = lim.estimate(solver, scen.stop, scen.sample_interval, len(probes))
    extra["estimate"] = est
    lim.check_cost(est, **keys)
    say(f"order {solver.order}, dt = {solver.dt:.3g} s: about {est['steps']:.3g} steps to "
        f"t = {est['t_end_s']:.4g} s (at most)")
    return scen, solver, probes
