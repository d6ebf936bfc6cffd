"""``cosim compare``: several scenarios side by side (e.g. an intact liver and partial
hepatectomies): a table of last-cycle means, minima and maxima, and a figure of the waveforms.

Quantities are named ``<vessel>@x<k>:<P|Q|A|u>`` (the standard probes, ``x0`` .. ``x4`` along
the vessel) or ``<component>.<variable>`` (a component's input or output). Each scenario runs
to its own stopping rule (typically its periodic state). Files written into ``--out``:
``comparison.csv`` (SI units), ``comparison.md`` (mmHg and ml/s, with the change against the
first scenario) and ``comparison.png``, and with ``versus`` (a value per scenario, e.g. the resected percentage)
``comparison_versus.png``: each quantity's last-cycle mean against that value, with
``measured`` relative changes (a CSV, :func:`read_measured`) drawn on the first scenario's
mean; all under the output-folder rules of ``cosim run``
(:class:`cosim.io.output_folder.OutputFolder`: the folder is checked before the first scenario
runs, only cosim's own files are replaced, each file appears complete, listed in
``.cosim-run.json``).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from cosim.core.errors import InputError
from cosim.core.units import MMHG
from cosim.io.output_folder import OutputFolder
from cosim.model.components.library import THRESHOLDS, flags


def _series(res, name: str):
    if ":" in name:
        probe, q = name.rsplit(":", 1)
        if q not in ("P", "Q", "A", "u"):
            raise InputError("unknown probe quantity", key="--show", value=name,
                             allowed="<vessel>@x<0-4>:P|Q|A|u")
        names = [p.name for p in res.probes]
        if probe not in names:
            raise InputError("unknown probe", key="--show", value=name,
                             allowed=", ".join(names[:20]))
        return res.series.t, res.probe(probe)[q]
    if res.components is None or name not in res.components.names:
        have = res.components.names if res.components is not None else []
        raise InputError("unknown component variable", key="--show", value=name,
                         allowed=", ".join(have) or "(the scenario has no components)")
    return res.components.t, res.components.values(name)


def _check_before_run(scen, show: list[str]):
    """Refuse, before anything runs, a quantity that cannot exist in ``scen``: an unknown
    probe or quantity letter, a variable its declared components do not have. (Components
    made at the run, such as the terminal FMUs, are checked on the results.)"""
    probes = [p.name for p in scen.probes()]
    components = getattr(scen, "components", {}) or {}
    for name in show:
        if ":" in name:
            probe, q = name.rsplit(":", 1)
            if q not in ("P", "Q", "A", "u"):
                raise InputError("unknown probe quantity", key="--show", value=name,
                                 allowed="<vessel>@x<0-4>:P|Q|A|u")
            if probe not in probes:
                raise InputError(f"no probe {probe!r} in {scen.path}", key="--show", value=name,
                                 allowed=", ".join(probes[:20]))
            continue
        comp, _, var = name.partition(".")
        if comp in components:
            variables = components[comp].fmu.variables
            if var not in variables:
                raise InputError(f"component {comp!r} of {scen.path} has no variable {var!r}",
                                 key="--show", value=name,
                                 allowed=", ".join(sorted(variables)[:30]))


def _unit(name: str) -> tuple[float, str]:
    """Display scale and unit of a quantity (mmHg, ml/s, cm^2, cm/s)."""
    q = name.rsplit(":", 1)[1] if ":" in name else name.rsplit(".", 1)[1]
    if q.startswith("P"):
        return 1 / MMHG, "mmHg"
    if q.startswith("q"):              # per mass of tissue, m3/s/kg
        return 6e4, "ml/min/g"
    if q.startswith("Q"):
        return 1e6, "ml/s"
    if q == "A":
        return 1e4, "cm^2"
    if q == "u":
        return 100.0, "cm/s"
    return 1.0, "SI"


FILES = ("comparison.csv", "comparison.md", "comparison.png")
VERSUS_FILE = "comparison_versus.png"
MEASURED_COLUMNS = ("quantity", "x", "change_percent", "sd_percent", "label")


def parse_versus(text: str, n_scenarios: int) -> tuple[str, list[float]]:
    """``"LABEL=V1,V2,..."`` (one value per scenario) -> (label, values)."""
    label, sep, values = text.rpartition("=")
    try:
        numbers = [float(v) for v in values.split(",")]
    except ValueError:
        numbers = []
    if not sep or not label.strip() or len(numbers) != n_scenarios:
        raise InputError("needs a label and one number per scenario", key="--versus",
                         value=text, allowed=f"LABEL=V1,...,V{n_scenarios}, e.g. "
                         f"'resection [%]=0,30,...' ({n_scenarios} values)")
    return label.strip(), numbers


def read_measured(path: Path, show: list[str]) -> list[dict]:
    """Measured relative changes to draw: a CSV with the columns ``quantity`` (a ``--show``
    name), ``x`` (on the ``--versus`` axis), ``change_percent`` (100 (after - before) /
    before), ``sd_percent`` (may be empty) and ``label`` (the study); rows of quantities not
    shown are skipped, but at least one row must be of a shown quantity."""
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            header = reader.fieldnames or []
    except OSError as err:
        raise InputError(f"cannot read the measured data: {err.strerror or err}",
                         source=str(path), key="--measured", value=str(path),
                         allowed="a readable CSV file") from None
    missing = [c for c in MEASURED_COLUMNS if c not in header]
    if not missing and not rows:
        raise InputError("the measured data has no rows", source=str(path), key="--measured",
                         value=str(path), allowed="a CSV with one row per measured change")
    if missing:
        raise InputError(f"the measured data lacks the columns {', '.join(missing)}",
                         source=str(path), key="--measured", value=str(path),
                         allowed="a CSV with the columns " + ", ".join(MEASURED_COLUMNS))
    out = []
    for k, raw in enumerate(rows, start=2):
        row = {c: (raw.get(c) or "").strip() for c in MEASURED_COLUMNS}   # a short row: ""
        if row["quantity"] not in show:
            continue
        try:
            out.append({"quantity": row["quantity"], "x": float(row["x"]),
                        "change": float(row["change_percent"]),
                        "sd": float(row["sd_percent"]) if row["sd_percent"] else 0.0,
                        "label": row["label"]})
        except ValueError:
            raise InputError(f"line {k}: x, change_percent and sd_percent must be numbers",
                             source=str(path), key="--measured",
                             value=f"{row['x']}, {row['change_percent']}, {row['sd_percent']}",
                             allowed="numbers (sd_percent may be empty)") from None
    if not out:                          # a typo in a quantity would draw no point at all
        raise InputError("no measured quantity is one that is shown", source=str(path),
                         key="--measured",
                         value=sorted({(r.get("quantity") or "").strip() for r in rows}),
                         allowed="rows whose quantity is a --show name: " + ", ".join(show))
    return out


def compare(paths: list[Path], show: list[str], out, progress=None, *,
            force: bool = False, versus: str | None = None,
            measured: Path | None = None) -> list[Path]:
    """Run each scenario, then write the table and the figure into the output folder ``out``
    (a path, checked before the first run; ``force`` as for ``cosim run``); with ``versus``
    (``"LABEL=V1,V2,..."``) also the means against those values, with the ``measured``
    relative changes; returns the files written."""
    import os

    # lazy: pydantic and the numba kernels, once a comparison runs (cosim/app/* is measured by
    # tests/app/test_startup_imports.py)
    from cosim.io import loader
    from cosim.solve.run_loop import run
    if len(paths) < 1:
        raise InputError("give at least one scenario", key="SCENARIOS")
    if not show:
        raise InputError("give at least one quantity", key="--show",
                         allowed="<vessel>@x<0-4>:P|Q|A|u or <component>.<variable>")
    for path in paths[1:]:      # prepare() checks the first scenario's folder
        if Path(os.path.realpath(Path(out).expanduser())) == \
                Path(os.path.realpath(Path(path).parent)):
            raise InputError("the output folder is a scenario's own folder", source=str(out),
                             key="--out", allowed="another folder, e.g. out/comparison")
    if measured is not None and versus is None:
        raise InputError("the measured data are drawn against --versus", key="--measured",
                         value=str(measured), allowed="--measured together with --versus")
    axis = parse_versus(versus, len(paths)) if versus is not None else None
    points = read_measured(Path(measured), show) if measured is not None else []
    names = FILES + ((VERSUS_FILE,) if axis else ())
    folder = OutputFolder.prepare(out, scenario=Path(paths[0]), force=force, names=set(names))
    scenarios = [loader.load(path) for path in paths]
    for scen in scenarios:               # names a scenario knows before it runs
        _check_before_run(scen, show)
    rows = []
    curves = {name: [] for name in show}
    labels = []
    flagged = []
    for path, scen in zip(paths, scenarios):
        if progress:
            progress(f"running {path} ...")
        res = run(scen.solver(), probes=scen.probes(), stop=scen.stop,
                  sample_interval=scen.sample_interval, period=scen.period)
        sl = res.last_cycle()
        labels.append(Path(path).stem)
        for name in show:
            t, v = _series(res, name)
            t, v = t[sl], v[sl]
            mean = float(np.trapezoid(v, t) / (t[-1] - t[0])) if len(t) > 1 else float(v[0])
            rows.append({"scenario": Path(path).stem, "quantity": name, "mean": mean,
                         "min": float(v.min()), "max": float(v.max()),
                         "stop": res.stop.reason})
            curves[name].append((t - t[0], v))
        flagged += [f"{Path(path).stem}: {line}" for line in _flags(res, sl)]
    files = {name: folder.temporary(name) for name in names}
    try:
        with open(files["comparison.csv"], "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        files["comparison.md"].write_text(_markdown(rows, labels, show, flagged))
        _figure(curves, labels, files["comparison.png"])
        if axis:
            _versus_figure(rows, show, axis, points, files[VERSUS_FILE])
        return folder.commit(files)
    except OSError as err:
        raise InputError(f"cannot write the comparison: {err.strerror or err}",
                         source=folder.given, key="--out",
                         allowed="a writable folder with free space") from None
    finally:
        for tmp in files.values():
            tmp.unlink(missing_ok=True)


def _flags(res, sl) -> list[str]:
    """The clinical thresholds the run's components pass over the last cycle
    (:data:`cosim.model.components.library.THRESHOLDS`)."""
    out = []
    for comp in res.solver.components:
        model = comp.fmu.model_name
        if model not in THRESHOLDS or res.components is None:
            continue
        means = {}
        for th in THRESHOLDS[model]:
            name = f"{comp.name}.{th.variable}"
            if name in res.components.names:
                t, v = res.components.t[sl], res.components.values(name)[sl]
                means[th.variable] = float(np.trapezoid(v, t) / (t[-1] - t[0]))
        out += flags(model, comp.name, means)
    return out


def _markdown(rows, labels, show, flagged=()) -> str:
    lines = ["| quantity | " + " | ".join(labels) + " |",
             "| --- | " + " | ".join("---" for _ in labels) + " |"]
    for name in show:
        scale, unit = _unit(name)
        mine = [r for r in rows if r["quantity"] == name]
        base = mine[0]["mean"]
        cells = []
        for k, r in enumerate(mine):
            cell = f"{r['mean'] * scale:.4g} ({r['min'] * scale:.3g}-{r['max'] * scale:.3g})"
            if k and base != 0:
                cell += f", {100 * (r['mean'] / base - 1):+.1f} %"
            cells.append(cell)
        lines.append(f"| {name} [{unit}] | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Mean over the last cycle (min-max), and the change of the mean against "
                 f"{labels[0]}.")
    if flagged:
        lines += ["", "Flags:", ""] + [f"* {line}" for line in flagged]
    return "\n".join(lines) + "\n"


def _panels(n: int, max_cols: int, size: tuple[float, float]):
    """A figure of ``n`` panels in rows of at most ``max_cols``, each ``size`` inches: a bare
    Figure on the Agg canvas (no pyplot, no GUI backend, nothing global to close)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    cols = min(n, max_cols)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(size[0] * cols, size[1] * rows), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, squeeze=False)


def _figure(curves, labels, path: Path):
    n = len(curves)
    fig, axes = _panels(n, 3, (5.5, 3.8))
    for ax, (name, series) in zip(axes.flat, curves.items()):
        scale, unit = _unit(name)
        for (t, v), label in zip(series, labels):
            ax.plot(t, v * scale, label=label)
        ax.set(title=name, xlabel="time in last cycle [s]", ylabel=f"[{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.savefig(path, dpi=100, format="png")


def _versus_figure(rows, show, axis, points, path: Path):
    """Each quantity's mean against the ``--versus`` values; a measured relative change c is
    drawn at ``base (1 + c/100)``, ``base`` the first scenario's mean (so studies of other
    species and baselines compare by their relative change)."""
    label, xs = axis
    n = len(show)
    fig, axes = _panels(n, 4, (4.2, 3.4))
    markers = "osD^v<>pPX*h"
    studies = sorted({p["label"] for p in points})
    for ax, name in zip(axes.flat, show):
        scale, unit = _unit(name)
        means = [r["mean"] * scale for r in rows if r["quantity"] == name]
        order = np.argsort(xs)
        ax.plot(np.asarray(xs)[order], np.asarray(means)[order], "k-", lw=1.5, label="cosim")
        ax.plot(np.asarray(xs)[order], np.asarray(means)[order], "k.", ms=6)
        seen = set()
        for p in points:
            if p["quantity"] != name:
                continue
            k = studies.index(p["label"])
            y, dy = means[0] * (1 + p["change"] / 100), abs(means[0]) * p["sd"] / 100
            ax.errorbar(p["x"], y, yerr=dy or None, fmt=markers[k % len(markers)],
                        color=f"C{k % 10}", ms=6, capsize=3,
                        label=None if p["label"] in seen else p["label"])
            seen.add(p["label"])
        ax.set(title=name, xlabel=label, ylabel=f"[{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.savefig(path, dpi=100, format="png")
