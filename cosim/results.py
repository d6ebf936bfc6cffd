"""Results on disk: waveforms (CSV, SI units), summary.json and plots, written atomically.

Files of a run (``DIR`` is the output folder):

* ``<vessel>_P.csv``, ``<vessel>_Q.csv``, ``<vessel>_A.csv``, ``<vessel>_u.csv``: the last cardiac
  cycle at ``x = 0, L/4, L/2, 3L/4, L``; header ``t,x0,x1,x2,x3,x4``; SI units (Pa, m^3/s, m^2,
  m/s), as openBF writes them;
* ``probe_<name>.csv``: the whole run at each user probe, header ``t,A,Q,u,P`` (SI);
* ``summary.json``: status, stop reason, periodic-state verdict, counters, timings, versions;
* ``waveforms.png``: pressure [mmHg] and flow [ml/s] over the last cycle along the vessel and at
  the probes, and the pressure history at mid-length.

Everything is first written into a temporary folder beside ``DIR`` and moved into ``DIR`` only
when complete, so a failed run never leaves a half-written file.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from cosim.run import RunResult
from cosim.units import MMHG


@contextlib.contextmanager
def atomic_directory(out: Path):
    """Yield a temporary folder; on success move its files into ``out`` (created if needed)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        yield tmp
        out.mkdir(parents=True, exist_ok=True)
        for f in sorted(tmp.iterdir()):
            os.replace(f, out / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _write_csv(path: Path, header: list[str], columns: list[np.ndarray]):
    data = np.column_stack(columns)
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.10e")


def write_result(result: RunResult, out: Path, *, plots: bool = True,
                 extra_summary: dict | None = None) -> list[Path]:
    """Write a (complete or failed) run's files into ``out``; returns the paths written."""
    written = []
    with atomic_directory(out) as tmp:
        names = [p.name for p in result.probes]
        vessel = result.solver.vessel.name
        std = [f"{vessel}@x{i}" for i in range(5)]
        series = result.series
        if result.status == "ok" and all(s in names for s in std):
            sl = result.last_cycle()
            idx = [names.index(s) for s in std]
            t = series.t[sl]
            for q in ("P", "Q", "A", "u"):
                vals = series.values(q)[sl][:, idx]
                _write_csv(tmp / f"{vessel}_{q}.csv", ["t"] + [f"x{i}" for i in range(5)],
                           [t] + [vals[:, k] for k in range(5)])
        for j, p in enumerate(result.probes):
            if p.name in std:
                continue
            _write_csv(tmp / f"probe_{_safe(p.name)}.csv", ["t", "A", "Q", "u", "P"],
                       [series.t] + [series.values(q)[:, j] for q in ("A", "Q", "u", "P")])
        summary = result.summary()
        if extra_summary:
            summary.update(extra_summary)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default) + "\n")
        if plots and series.n > 1:
            plot_waveforms(result, tmp / "waveforms.png")
        written = [out / f.name for f in sorted(tmp.iterdir())]
    return written


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def plot_waveforms(result: RunResult, path: Path):
    """Pressure and flow over the last cycle at the probes, and the pressure history."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = result.series
    sl = result.last_cycle()
    t = series.t[sl]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2), constrained_layout=True)
    L = result.solver.vessel.length
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(result.probes)))
    for j, p in enumerate(result.probes):
        label = f"{p.name} (x = {100 * p.x:.3g} cm)" if "@" not in p.name else f"x = {p.x / L:.2f} L"
        axes[0].plot(t - t[0], series.values("P")[sl, j] / MMHG, color=colors[j], label=label)
        axes[1].plot(t - t[0], series.values("Q")[sl, j] * 1e6, color=colors[j], label=label)
    axes[0].set(xlabel="time in last cycle [s]", ylabel="pressure [mmHg]",
                title=f"{result.solver.vessel.name}: pressure")
    axes[1].set(xlabel="time in last cycle [s]", ylabel="flow [ml/s]", title="flow")
    axes[0].legend(fontsize=7)
    mid = [p.name for p in result.probes].index(f"{result.solver.vessel.name}@x2") \
        if f"{result.solver.vessel.name}@x2" in [p.name for p in result.probes] else 0
    axes[2].plot(series.t, series.values("P")[:, mid] / MMHG, lw=0.8)
    axes[2].set(xlabel="time [s]", ylabel="pressure [mmHg]",
                title=f"whole run at {result.probes[mid].name}")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{result.stop.reason}", fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)
