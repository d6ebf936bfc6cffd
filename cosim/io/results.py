"""Results on disk: waveforms (CSV, SI units), summary.json and plots, written atomically.

Files of a run (``DIR`` is the output folder):

* for every vessel, ``<vessel>_P.csv``, ``<vessel>_Q.csv``, ``<vessel>_A.csv``, ``<vessel>_u.csv``:
  the last cardiac cycle at ``x = 0, L/4, L/2, 3L/4, L`` (the probes ``<vessel>@x0`` ..
  ``<vessel>@x4``); header ``t,x0,x1,x2,x3,x4``; SI units (Pa, m^3/s, m^2, m/s), openBF's layout;
* ``probe_<name>.csv``: the whole run at each user probe, header ``t,A,Q,u,P`` (SI); after a
  numerical failure or an interrupt, every probe (the standard ones included) up to there;
* ``component_<name>.csv``: every input and output of each 0-D component (FMU) over the last
  cycle (after a numerical failure or an interrupt: the whole run), header
  ``t,<variable>,...``, SI units;
* ``summary.json``: status, stop reason, periodic-state verdict, counters (FMU calls, steps,
  trial steps, rollbacks and interface iterations of every component), timings, versions;
* ``waveforms.png``: pressure [mmHg] and flow [ml/s] over the last cycle at mid-length of the
  vessels (a selection of 12 in large networks) and at the probes, the pressure range along the
  network, and the pressure history of the first vessel; with components, their flows [ml/s]
  and pressures [mmHg] over the last cycle.

Each file is written under a temporary name inside ``DIR`` and renamed into place when
complete (:mod:`cosim.io.output_folder`): no half-written file, no file of an earlier run beside
this run's, and nothing in ``DIR`` that cosim did not write is touched. The whole-run histories
are written while the run lasts (:class:`HistoryStream`), so an interrupted run of any length
is written within a second; numbers are formatted by compiled code (:mod:`cosim.io.csv_text`).
File names come from the names of vessels, probes and components
(:func:`~cosim.io.output_folder.safe_name`); two names giving one file are refused before
anything is written (:func:`run_file_names`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from cosim.io.csv_text import csv_rows
from cosim.io.output_folder import MANIFEST, OutputFolder, refuse_shared_names, safe_name
from cosim.solve.run_loop import COMPLETE, RunResult
from cosim.core.errors import InputError
from cosim.core.files import TMP_PREFIX
from cosim.core.units import MMHG

CSV_BLOCK = 65536
"""Rows written at a time: a long probe history is never held twice in memory."""


def run_file_names(vessels: list[str], probes: list[str],
                   components: list[str] = (), *, source: str | None = None) -> set[str]:
    """Every file name a run of these vessels, probes (the standard ``<vessel>@x<i>`` ones
    included) and components may write. Raises InputError, naming both names and the file,
    when two of them would write the same file (``A/1`` and ``A_1``, a probe named twice):
    one series would silently replace the other."""
    entries = [(n, "file", n) for n in ("summary.json", "waveforms.png", MANIFEST)]
    entries += [(f"{safe_name(v)}_{q}.csv", "vessel", v) for v in vessels for q in "PQAu"]
    entries += [(f"probe_{safe_name(p)}.csv", "probe", p) for p in probes]
    entries += [(f"component_{safe_name(c)}.csv", "component", c) for c in components]
    seen: set = set()
    for kind, names in (("probe", probes), ("vessel", vessels), ("component", components)):
        for n in names:
            if (kind, n) in seen:
                raise InputError(f"two {kind}s are named {n!r}: both would be written to "
                                 f"{_file_of(kind, n)}", source=source, key="name", value=n,
                                 allowed=f"a different name for each {kind}")
            seen.add((kind, n))
    return set(refuse_shared_names(entries, source=source))


def _file_of(kind: str, name: str) -> str:
    return {"probe": f"probe_{safe_name(name)}.csv", "vessel": f"{safe_name(name)}_P.csv",
            "component": f"component_{safe_name(name)}.csv"}[kind]


def _rows_text(block: np.ndarray) -> bytes:
    """Rows of ``block`` as CSV text, ``%.10e`` as ``numpy.savetxt`` writes them (compiled:
    :func:`cosim.io.csv_text.csv_rows`, several times faster than savetxt)."""
    return csv_rows(block)


class _CsvFile:
    """A CSV file written in parts, its size and SHA-256 kept as it grows. The file is open
    only while a part is written (a network of a thousand probes streams a thousand files)."""

    def __init__(self, path: Path, header: list[str]):
        self.path = path
        self._hash = hashlib.sha256()
        self._size = 0
        path.write_bytes(b"")
        self.write((",".join(header) + "\n").encode("ascii"))

    def write(self, data: bytes):
        with open(self.path, "ab") as f:
            f.write(data)
        self._hash.update(data)
        self._size += len(data)

    def rows(self, columns: list[np.ndarray]):
        n = len(columns[0]) if columns else 0
        for i in range(0, n, CSV_BLOCK):
            self.write(_rows_text(np.column_stack([np.asarray(c[i:i + CSV_BLOCK])
                                                   for c in columns])))

    def close(self) -> dict:
        """The file's fingerprint (as :func:`~cosim.io.output_folder.fingerprint`)."""
        return {"size": self._size, "sha256": self._hash.hexdigest()}


def _write_csv(path: Path, header: list[str], columns: list[np.ndarray]) -> dict:
    f = _CsvFile(path, header)
    try:
        f.rows(columns)
    finally:
        fp = f.close()
    return fp


class HistoryStream:
    """The whole-run histories (``probe_<name>.csv`` of every probe, ``component_<name>.csv``
    of every component) written to temporary files in the output folder while the run lasts,
    so that an interrupted or failed run of any length has its files complete within a second.

    The run loop calls it after every chunk (``run(..., recorded=stream)``); it writes the rows
    recorded since its last write once they hold more than ``backlog`` values (a short run
    writes nothing before its end). At the end :func:`write_result` adds the rest and commits
    the files a run of that status keeps; the others are removed."""

    BACKLOG = 2e5
    """Values left unwritten at most (formatted at 0.05-0.3 us each: well under a second)."""

    def __init__(self, folder: OutputFolder, backlog: float = BACKLOG):
        csv_rows(np.ones((1, 1)))     # the formatter compiled (or loaded) before the run
        self.folder = folder
        self.backlog = backlog
        self.files: dict[str, _CsvFile] = {}
        self._probe_rows = 0
        self._comp_rows = 0
        self._probe_file: dict[int, str] = {}
        self._comp_cols: dict[str, list[int]] = {}

    def __call__(self, result: RunResult):
        width = 1 + 4 * result.series.n_probes
        cs = result.components
        cwidth = 1 + len(cs.names) if cs is not None else 0
        backlog = (result.series.n - self._probe_rows) * width
        if cs is not None:
            backlog += (cs.n - self._comp_rows) * cwidth
        if backlog > self.backlog:
            self.flush(result)

    def flush(self, result: RunResult):
        """Write every row recorded so far."""
        series = result.series
        if not self._probe_file:
            for j, p in enumerate(result.probes):
                name = f"probe_{safe_name(p.name)}.csv"
                self._probe_file[j] = name
                self.files[name] = _CsvFile(self.folder.temporary(name), ["t", "A", "Q", "u", "P"])
        r0, r1 = self._probe_rows, series.n
        if r1 > r0:
            npr = series.n_probes
            for b in range(r0, r1, CSV_BLOCK):
                block = series.rows(b, min(r1, b + CSV_BLOCK))
                for j, name in self._probe_file.items():
                    cols = [0] + [1 + q * npr + j for q in range(4)]
                    self.files[name].write(_rows_text(block[:, cols]))
            self._probe_rows = r1
        cs = result.components
        if cs is None:
            return
        if not self._comp_cols:
            for comp, names in _by_component(cs.names).items():
                name = f"component_{safe_name(comp)}.csv"
                self._comp_cols[name] = [cs.names.index(n) for n in names]
                self.files[name] = _CsvFile(self.folder.temporary(name),
                                            ["t"] + [n.split(".", 1)[-1] for n in names])
        c0, c1 = self._comp_rows, cs.n
        if c1 > c0:
            t = cs.t[c0:c1]
            for name, idx in self._comp_cols.items():
                self.files[name].rows([t] + [cs.values(cs.names[i])[c0:c1] for i in idx])
            self._comp_rows = c1

    def close(self):
        """Close the files (they stay until committed or discarded)."""
        for f in self.files.values():
            f.close()


def _by_component(names: list[str]) -> dict[str, list[str]]:
    """``<component>.<variable>`` names by component."""
    by_comp: dict[str, list[str]] = {}
    for name in names:
        comp = name.split(".", 1)[0] if "." in name else name
        by_comp.setdefault(comp, []).append(name)
    return by_comp


def _folder(out) -> OutputFolder:
    return out if isinstance(out, OutputFolder) else OutputFolder.prepare(out)


def write_result(result: RunResult, out, *, plots: bool = True,
                 extra_summary: dict | None = None,
                 stream: HistoryStream | None = None) -> list[Path]:
    """Write a run's files into ``out`` (a path, checked by :class:`OutputFolder`, or a
    prepared :class:`OutputFolder`); returns the paths written.

    A complete run (status ``ok`` or ``no_periodic_state``) writes the last-cycle waveforms,
    the user probes' histories and, if ``plots``, the plot; a failed or interrupted one writes
    every probe's history (the standard ones included) up to where it stopped, and no plot.
    The data files and ``summary.json`` are in place before the plot is drawn: a run stopped
    while plotting keeps them. ``stream``: the :class:`HistoryStream` the run wrote its
    histories to (its files are completed and committed here)."""
    folder = _folder(out)
    written = write_data(result, folder, extra_summary, stream=stream)
    if plots and result.status in COMPLETE and result.series.n > 1:
        written += write_plot(result, folder)
    return written


def write_plot(result: RunResult, out) -> list[Path]:
    """``waveforms.png`` of a complete run, added to the files already in ``out``."""
    folder = _folder(out)
    tmp = folder.temporary("waveforms.png")
    try:
        plot_waveforms(result, tmp)
        return folder.commit({"waveforms.png": tmp}, add=True)
    finally:
        tmp.unlink(missing_ok=True)
        folder.discard_temporaries()


def amend_summary(out, changes: dict) -> list[Path]:
    """Rewrite ``summary.json`` of the run committed last in ``out`` with ``changes`` (a run
    interrupted while its plot was drawn: status ``interrupted``, its data files kept)."""
    folder = _folder(out)
    summary = json.loads((folder.path / "summary.json").read_text())
    summary.update(changes)
    tmp = folder.temporary("summary.json")
    try:
        tmp.write_text(json.dumps(summary, indent=2, default=_json_default) + "\n")
        return folder.commit({"summary.json": tmp}, add=True)
    finally:
        folder.discard_temporaries()


def write_data(result: RunResult, folder: OutputFolder, extra_summary: dict | None = None, *,
               stream: HistoryStream | None = None) -> list[Path]:
    """The CSV files and ``summary.json`` of a run, committed together (no plot)."""
    files: dict[str, Path] = {}
    prints: dict[str, dict] = {}
    stream = stream or HistoryStream(folder)
    try:
        names = [p.name for p in result.probes]
        run_file_names(list(result.solver.names), names,
                       list(_by_component(result.components.names)) if result.components
                       is not None else [])
        series = result.series
        complete = result.status in COMPLETE
        std = set()
        sl = result.last_cycle()
        t = series.t[sl]
        for vessel in result.solver.names:
            cols = [f"{vessel}@x{i}" for i in range(5)]
            std.update(cols)
            if not complete or not all(c in names for c in cols):
                continue
            idx = [names.index(c) for c in cols]
            for q in ("P", "Q", "A", "u"):
                vals = np.asarray(series.values(q)[sl])[:, idx]
                name = f"{safe_name(vessel)}_{q}.csv"
                files[name] = folder.temporary(name)
                prints[name] = _write_csv(files[name], ["t"] + [f"x{i}" for i in range(5)],
                                          [t] + [vals[:, k] for k in range(5)])
        stream.flush(result)
        keep = {f"probe_{safe_name(p.name)}.csv" for p in result.probes
                if not (complete and p.name in std)}
        if result.components is not None and complete:
            _write_components(result, folder, files, prints)
        elif result.components is not None:
            keep |= set(stream._comp_cols)
        for name, f in stream.files.items():
            fp = f.close()
            if name in keep:
                files[name], prints[name] = f.path, fp
        summary = result.summary()
        if extra_summary:
            summary.update(extra_summary)
        files["summary.json"] = folder.temporary("summary.json")
        files["summary.json"].write_text(json.dumps(summary, indent=2, default=_json_default)
                                         + "\n")
        return folder.commit(files, fingerprints=prints)
    finally:
        stream.close()
        folder.discard_temporaries()


@contextlib.contextmanager
def atomic_directory(out):
    """A temporary folder whose files become ``out``'s together when the block ends without an
    error (``cosim compare``). ``out`` is checked as an output folder
    (:class:`~cosim.io.output_folder.OutputFolder`: created if missing, refused if it holds
    files cosim did not write) and the files are committed through it."""
    folder = _folder(out)
    tmp = Path(tempfile.mkdtemp(prefix=TMP_PREFIX + "dir-", dir=folder.path))
    try:
        yield tmp
        files = {}
        for f in sorted(tmp.iterdir()):
            if f.is_file():
                files[f.name] = folder.temporary(f.name)
                os.replace(f, files[f.name])
        folder.commit(files)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        folder.discard_temporaries()


def write_summary_only(out, summary: dict) -> list[Path]:
    """A run that stopped before its first step (input error, numerical failure at the start,
    interrupt): ``summary.json`` alone, replacing an earlier run's files."""
    folder = _folder(out)
    tmp = folder.temporary("summary.json")
    try:
        tmp.write_text(json.dumps(summary, indent=2, default=_json_default) + "\n")
        return folder.commit({"summary.json": tmp})
    finally:
        folder.discard_temporaries()


def _write_components(result: RunResult, folder, files: dict, prints: dict):
    """``component_<name>.csv`` of every component over the last cycle."""
    cs = result.components
    sl = result.last_cycle()
    for comp, names in _by_component(cs.names).items():
        name = f"component_{safe_name(comp)}.csv"
        files[name] = folder.temporary(name)
        prints[name] = _write_csv(files[name], ["t"] + [n.split(".", 1)[-1] for n in names],
                                  [cs.t[sl]] + [cs.values(n)[sl] for n in names])


def _component_curves(result: RunResult, most: int = 6):
    """(flows, pressures): [(label, values)] of the components' variables, by unit; ports
    first, then totals before per-part variables (``Q_a`` before ``Q_a_1``), at most ``most``."""
    import re
    cs = result.components
    solver = result.solver
    ports = {(p.component.name, v) for p in (getattr(c, "ports", []) for c in
                                               solver.components) for p in p
             for v in (p.input.name, p.output.name)}
    ranked = []
    for q, (c, var) in enumerate(solver.component_vars[:len(cs.names)]):
        comp = solver.components[c]
        rank = 0 if (comp.name, var) in ports else (2 if re.search(r"_\d+$", var) else 1)
        ranked.append((rank, q, comp.fmu.variables[var].unit, cs.names[q]))
    flows, pressures = [], []
    for _, q, unit, label in sorted(ranked):
        if unit in ("m3/s", "m^3/s") and len(flows) < most:
            flows.append((label, cs.values(label)))
        elif unit == "Pa" and len(pressures) < most:
            pressures.append((label, cs.values(label)))
    return flows, pressures


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


PLOT_DPI = 100
NICE_STEPS = [1, 2, 2.5, 5, 10]
"""Tick spacings (times a power of ten) of the plots' axes."""
PNG_COMPRESSION = 1
"""zlib level of ``waveforms.png``: 1 encodes in about a third of the default 6's time, and a
plot of lines on white compresses nearly as well."""


def plot_waveforms(result: RunResult, path: Path):
    """Waveforms over the last cycle, the pressure range along the network, the history; with
    components, their flows and pressures. Pressures in mmHg, flows in ml/s, times in s.

    Drawn on a bare Figure on the Agg canvas (no pyplot, no GUI backend, nothing global to
    close), with fixed margins (a layout engine draws every text twice), titles at a fixed
    height (else each is placed clear of the axes' decorations, measured first) and at most
    five or six ticks an axis (each tick is two lines and a text to lay out and render)."""
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    series = result.series
    sl = result.last_cycle()
    t = series.t[sl] - series.t[sl][0]
    names = [p.name for p in result.probes]
    vessels = result.solver.names
    shown = vessels if len(vessels) <= 12 else [vessels[int(i)] for i in
                                                np.linspace(0, len(vessels) - 1, 12)]
    curves = [(f"{v}@x2", v) for v in shown if f"{v}@x2" in names]
    curves += [(p.name, f"{p.name} ({p.vessel}, x = {100 * p.x:.3g} cm)")
               for p in result.probes if "@x" not in p.name]
    comps = result.components is not None and result.components.n == series.n
    counters = result.solver.counters().get("components", {}) if comps else {}
    lines = [f"{name}: {c['model']} (FMI {c['fmi_version']}, {c['interface']}), "
             f"{c['steps']} steps, {c['trial_steps']} trial steps" for name, c in
             list(counters.items())[:8]]
    if comps:       # two rows of three: the vessels' four panels, the components' two
        fig = Figure(figsize=(15, 8.4))
        grid = fig.subplots(2, 3)
        axes, extra = [grid[0, 0], grid[0, 1], grid[0, 2], grid[1, 0]], grid[1, 1:]
        bottom = 0.12 + 0.013 * len(lines)          # room for the components' lines below
        fig.subplots_adjust(left=0.05, right=0.99, wspace=0.22, top=0.93, bottom=bottom,
                            hspace=0.5 if 1 < len(vessels) <= 12 else 0.42)   # names below
        fig.text(0.05, bottom - 0.075, "\n".join(lines), va="top", fontsize=7,
                 family="monospace")
    else:
        fig = Figure(figsize=(17, 4.6))
        axes, extra = fig.subplots(1, 4), []
        fig.subplots_adjust(left=0.045, right=0.99, wspace=0.24, top=0.86, bottom=0.25)
    FigureCanvasAgg(fig)
    colors = colormaps["viridis"](np.linspace(0, 0.9, max(len(curves), 1)))
    P_all = series.values("P")
    for (name, label), col in zip(curves, colors):
        j = names.index(name)
        axes[0].plot(t, P_all[sl, j] / MMHG, color=col, label=label)
        axes[1].plot(t, series.values("Q")[sl, j] * 1e6, color=col, label=label)
    probes = " and probes" if len(curves) > len(shown) else ""
    axes[0].set(xlabel="time in last cycle [s]", ylabel="pressure [mmHg]")
    axes[0].set_title("pressure at mid-length" + probes, y=1.0)
    axes[1].set(xlabel="time in last cycle [s]", ylabel="flow [ml/s]")
    axes[1].set_title("flow at mid-length" + probes, y=1.0)
    axes[0].legend(fontsize=6, ncol=1 + len(curves) // 8)
    # pressure along the network: min, mean, max over the last cycle at x0..x4 of each vessel
    pos, lo, mean, hi, ticks = [], [], [], [], []
    for k, v in enumerate(vessels):
        cols = [f"{v}@x{i}" for i in range(5)]
        if not all(c in names for c in cols):
            continue
        P = P_all[sl][:, [names.index(c) for c in cols]] / MMHG
        pos.extend(list(k + np.linspace(0, 0.8, 5)) + [np.nan])   # NaN: no line between vessels
        lo.extend(list(P.min(0)) + [np.nan])
        mean.extend(list(P.mean(0)) + [np.nan])
        hi.extend(list(P.max(0)) + [np.nan])
        ticks.append(k + 0.4)
    if pos:
        axes[2].fill_between(pos, lo, hi, alpha=0.3, step=None, label="min-max")
        axes[2].plot(pos, mean, ".-", ms=3, label="mean")
        if len(vessels) == 1:
            axes[2].set_xticks(ticks, [f"{vessels[0]} (x = 0 .. L)"], fontsize=7)
        elif len(vessels) <= 12:
            axes[2].set_xticks(ticks, vessels, rotation=45, ha="right", fontsize=7)
        axes[2].legend(fontsize=7)
    axes[2].set(ylabel="pressure [mmHg]",
                xlabel="vessel (x = 0 .. L within each)" if len(vessels) > 12 else "")
    axes[2].set_title("pressure along the network (last cycle)", y=1.0)
    first = names.index(f"{vessels[0]}@x2") if f"{vessels[0]}@x2" in names else 0
    every = max(1, series.n // 100_000)   # a long history is drawn from every k-th sample
    axes[3].plot(series.t[::every], P_all[::every, first] / MMHG, lw=0.8)
    axes[3].set(xlabel="time [s]", ylabel="pressure [mmHg]")
    axes[3].set_title(f"whole run at {names[first]}", y=1.0)
    if comps:
        flows, pressures = _component_curves(result)
        for ax, curves_, scale, what, unit in (
                (extra[0], flows, 1e6, "flow", "ml/s"),
                (extra[1], pressures, 1 / MMHG, "pressure", "mmHg")):
            for label, vals in curves_:
                ax.plot(t, vals[sl] * scale, label=label)
            ax.set(xlabel="time in last cycle [s]", ylabel=f"{what} [{unit}]")
            ax.set_title(f"components: {what}s", y=1.0)
            if curves_:
                ax.legend(fontsize=6)
    for ax in list(axes) + list(extra):
        ax.grid(alpha=0.3)
        ax.yaxis.set_major_locator(MaxNLocator(5, steps=NICE_STEPS))
        if ax is not axes[2]:
            ax.xaxis.set_major_locator(MaxNLocator(6, steps=NICE_STEPS))
    fig.suptitle(result.stop.reason, fontsize=9)
    fig.savefig(path, dpi=PLOT_DPI, format="png", pil_kwargs={"compress_level": PNG_COMPRESSION})
