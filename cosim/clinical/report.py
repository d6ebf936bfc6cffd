"""Tables and the Markdown report of a cohort run (all written atomically, SI units in CSV).

* ``parameters.csv``: per subject the identifiable chain's ``beta``, ``R_p``, ``R_d``, ``R_ha``,
  ``R_pv``, ``R_l`` with standard deviations, the paper chain's values (``*_paper``), and the
  diagnostics (transit times, evaluations, bounds, the spread of the paper's ``DIFF``);
* ``validation.csv``: per subject and chain the cardiac output, the venous return and their
  relative error (Algorithm 3);
* ``twin.csv``: the twin experiment's true and estimated values;
* ``report.md`` with ``figures/*.png``.
"""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from cosim.core.errors import InputError

from .config import MMHG
from .runner import atomic_write
from .waveforms import plot_site_waveforms, site_waveform

PARAMS = ("beta", "R_p", "R_d", "R_ha", "R_pv", "R_l")
UNITS = {"beta": "Pa/m", "R_p": "Pa s/m^3", "R_d": "Pa s/m^3", "R_ha": "Pa s/m^3",
         "R_pv": "Pa s/m^3", "R_l": "Pa s/m^3"}


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def _csv(header, rows, comments=()) -> str:
    buf = io.StringIO()
    for c in comments:
        buf.write(f"# {c}\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([_fmt(x) for x in r])
    return buf.getvalue()


def parameter_rows(records: dict):
    header = ["subject", "status"]
    for p in PARAMS:
        header += [f"{p} [{UNITS[p]}]", f"{p}_sd [{UNITS[p]}]"]
    header += [f"{p}_paper [{UNITS[p]}]" for p in PARAMS]
    header += ["ptt_hg_measured [s]", "ptt_hg_model [s]", "ptt_dc_measured [s]",
               "ptt_dc_model [s]", "beta_hg [Pa/m]", "beta_dc [Pa/m]", "estimator_evaluations",
               "beta_on_bound", "beta_paper_on_bound", "paper_diff_spread [-]",
               "P_a [Pa]", "Q_a [m^3/s]", "simulations", "wall [s]", "notes"]
    rows = []
    for sid, r in records.items():
        row = [sid, r.get("status")]
        idn, pap = r.get("identifiable") or {}, r.get("paper") or {}
        for p in PARAMS:
            row += [idn.get(p), idn.get(f"{p}_sd")]
        row += [pap.get(p) for p in PARAMS]
        est = idn.get("estimates", {})
        hg, dc = est.get("h-g", {}), est.get("d-c", {})
        row += [hg.get("ptt_measured"), hg.get("transit_time"), dc.get("ptt_measured"),
                dc.get("transit_time"), hg.get("beta"), dc.get("beta"),
                sum(e.get("evaluations", 0) for e in est.values()) or None,
                idn.get("on_bound"), pap.get("on_bound"), pap.get("diff_spread"),
                idn.get("P_a"), idn.get("Q_a_alg2"), r.get("simulations"), r.get("wall_s"),
                "; ".join(r.get("notes", []) + [f"{k}: {v}" for k, v in
                                                r.get("errors", {}).items()]
                          + ([r["error"]] if r.get("error") else []))]
        rows.append(row)
    return header, rows


def validation_rows(records: dict):
    header = ["subject", "chain", "cardiac_output [m^3/s]", "venous_return [m^3/s]",
              "relative_error [-]", "Q_o [m^3/s]", "Q_a [m^3/s]", "Q_pv [m^3/s]", "Q_v [m^3/s]",
              "Q_n [m^3/s]", "liver_cycles"]
    rows = []
    for sid, r in records.items():
        for chain in ("paper", "identifiable"):
            c = r.get(chain)
            if not c:
                continue
            rows.append([sid, chain, c["cardiac_output"], c["venous_return"],
                         c["relative_error"], c["Q_n"] + c["Q_a"] + c["Q_pv"] - c["Q_v"],
                         c["Q_a"], c["Q_pv"], c["Q_v"], c["Q_n"],
                         c["liver_cycles"]])
    return header, rows


def mre(records: dict, chain: str) -> tuple[float, int]:
    e = [r[chain]["relative_error"] for r in records.values() if r.get(chain)]
    return (float(np.mean(e)) if e else math.nan), len(e)


def twin_rows(twin: list):
    header = ["case", "status", "quantity", "true", "paper", "identifiable", "identifiable_sd",
              "error_paper [-]", "error_identifiable [-]", "within_tolerance"]
    rows = []
    for c in twin:
        if c.get("status") == "failed":
            rows.append([c.get("case"), "failed", "", "", "", "", "", "", "", ""])
            continue
        for q, d in c["recovery"].items():
            rows.append([c["case"], "ok", q, d["true"], d.get("paper"), d.get("identifiable"),
                         d.get("identifiable_sd"), d.get("error_paper"),
                         d.get("error_identifiable"), d.get("within_tolerance")])
    return header, rows


def _stats(values):
    v = np.array([x for x in values if x is not None and math.isfinite(x)])
    if v.size == 0:
        return "-"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return f"{med:.3g} ({q1:.3g}-{q3:.3g})"


def write_report(out: Path, cohort, run, cfg, *, command: str = "") -> list[Path]:
    out = Path(out)
    records = {s.id: run.records[s.id] for s in cohort.subjects if s.id in run.records}
    label = "SYNTHETIC cohort (made-up subjects, not measurements of real people)" \
        if cohort.synthetic else "cohort as given by the user"
    comments = [f"cosim calibrate: {cohort.source} - {label}", "units in the header (SI)"]
    written = []
    h, rows = parameter_rows(records)
    atomic_write(out / "parameters.csv", _csv(h, rows, comments))
    h, rows = validation_rows(records)
    atomic_write(out / "validation.csv", _csv(h, rows, comments))
    written += [out / "parameters.csv", out / "validation.csv"]
    if run.twin:
        h, rows = twin_rows(run.twin)
        atomic_write(out / "twin.csv", _csv(h, rows, comments + ["twin experiment: "
                                                                 "synthetic measurements from "
                                                                 "known parameters"]))
        written.append(out / "twin.csv")
    figs = _figures(out / "figures", cohort, records, run.twin)
    written += figs
    atomic_write(out / "report.md", _markdown(cohort, records, run, cfg, figs, label, command))
    written.append(out / "report.md")
    return written


def _markdown(cohort, records, run, cfg, figs, label, command) -> str:
    ok = [r for r in records.values() if r.get("status") in ("ok", "partial")]
    failed = {k: r for k, r in records.items() if r.get("status") == "failed"}
    m_p, n_p = mre(records, "paper")
    m_i, n_i = mre(records, "identifiable")
    L = [f"# Calibration report: {Path(cohort.source).name}", "",
         f"**{label}.**" if cohort.synthetic else f"Cohort: {label}.", "",
         f"Command: `{command}`" if command else "", "",
         f"Subjects: {len(cohort.subjects) + len(cohort.errors)} in the file, "
         f"{len(cohort.errors)} rejected on reading, {len(ok)} calibrated, {len(failed)} failed. "
         f"Computed now: {run.computed}, reused from an earlier run: {run.reused}; engine "
         f"{run.engine}, {run.workers} worker(s), wall time {run.wall:.1f} s.", "",
         "## Validation (Algorithm 3)", "",
         "Mean relative error between venous return `Q_d + Q_e + Q_f + Q_h + Q_n` and cardiac "
         "output `Q_d + Q_e + Q_f + Q_h + Q_o` (the paper reports 1.3 %):", "",
         "| chain | subjects | MRE |", "| --- | --- | --- |",
         f"| paper (mean-flow criterion for beta) | {n_p} | {100 * m_p:.3g} % |",
         f"| identifiable (transit-time beta) | {n_i} | {100 * m_i:.3g} % |", "",
         "The two flows differ only by `Q_v - Q_a - Q_pv` of the liver circuit averaged over a "
         "cycle, which is zero in a periodic state: the check is nearly an identity (reading "
         f"notes, item 16). Here the liver circuit runs to its periodic state (relative change "
         f"of the cycle means below {cfg.liver_tolerance:g}), so the MRE measures that "
         "tolerance, not the estimates.", ""]
    L += ["## Parameters", "", "Median (interquartile range) over the calibrated subjects:", "",
          "| parameter | identifiable chain | paper chain | unit |", "| --- | --- | --- | --- |"]
    for p in PARAMS:
        L.append(f"| {p} | {_stats([(r.get('identifiable') or {}).get(p) for r in ok])} | "
                 f"{_stats([(r.get('paper') or {}).get(p) for r in ok])} | {UNITS[p]} |")
    on_b = sum(1 for r in ok if (r.get("paper") or {}).get("on_bound"))
    pap = [r for r in ok if r.get("paper")]
    spread = _stats([r["paper"].get("diff_spread") for r in pap])
    L += ["", f"Paper criterion: `beta` on a bound of the paper's range "
          f"{cfg.beta_paper_range[0]:.3g}-{cfg.beta_paper_range[1]:.3g} Pa/m for {on_b} of "
          f"{len(pap)} subjects; relative spread of `DIFF_beta` over the scan {spread} of the "
          "measured radial flow (the criterion barely depends on `beta`, reading notes item 17). "
          f"Subjects where the whole scan failed (no subcritical periodic state in the paper's "
          f"range, item 6): {sum(1 for r in ok if 'paper' in r.get('errors', {}))}.", ""]
    for f in figs:
        L += [f"![{f.stem}](figures/{f.name})", ""]
    if run.twin:
        L += ["## Twin experiment", "",
              "Synthetic measurements made by the forward model from known parameters (noise: "
              "transit time 1 ms, flows 5 %, distal velocity 2 cm/s), estimated back. Relative "
              "errors:", "", "| case | quantity | true | paper | identifiable (sd) |",
              "| --- | --- | --- | --- | --- |"]
        for c in run.twin:
            if c.get("status") == "failed":
                L.append(f"| {c.get('case')} | failed: {c.get('error', '')[:80]} | | | |")
                continue
            for q, d in c["recovery"].items():
                ep = d.get("error_paper")
                ei = d.get("error_identifiable")
                L.append(f"| {c['case']} | {q} | {d['true']:.4g} | "
                         f"{'-' if ep is None else f'{100 * ep:+.1f} %'} | "
                         f"{'-' if ei is None else f'{100 * ei:+.1f} %'}"
                         f"{'' if d.get('identifiable_sd') is None else ' (sd ' + format(d['identifiable_sd'] / d['true'] * 100, '.1f') + ' %)'} |")
        L.append("")
    if failed or cohort.errors:
        L += ["## Problems", ""]
        for sid, msg in cohort.errors.items():
            L.append(f"* {sid}: rejected on reading: {msg}")
        for sid, r in failed.items():
            L.append(f"* {sid}: {r.get('error', '').splitlines()[0]}")
        L.append("")
    L += ["## Method", "",
          "The paper's Algorithms 1-3 with the project's reading notes applied; every choice "
          "is in `docs/clinical.md`. Settings of this run:", "", "```",
          *[f"{k} = {v}" for k, v in cfg.to_dict().items()], "```", ""]
    return "\n".join(L)


def _figures(folder: Path, cohort, records: dict, twin) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    paths = []

    def save(fig, name):
        p = folder / name
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=90)
        plt.close(fig)
        atomic_write(p, buf.getvalue())
        paths.append(p)

    ok = {k: r for k, r in records.items() if r.get("status") in ("ok", "partial")}
    # the Doppler waveforms: the first subject's construction, and every subject's inflows
    if cohort.subjects:
        s0 = cohort.subjects[0]
        p = folder / f"doppler_{s0.id}.png"
        tmp = folder / f".doppler_{s0.id}.png.tmp.png"
        plot_site_waveforms(s0, ("o", "h", "d"), tmp,
                            title=f"{s0.id}: the paper's cycle from PS, ED, HR; smoothed; VTI-scaled")
        tmp.replace(p)
        paths.append(p)
        fig, axes = plt.subplots(1, 3, figsize=(10, 3), sharey=False)
        for ax, site in zip(axes, ("o", "h", "d")):
            for s in cohort.subjects:
                try:
                    w = site_waveform(s, site)
                except (ValueError, InputError):      # reported with the subject
                    continue
                ax.plot(w.t, 100 * w.u, lw=0.7, alpha=0.6)
            ax.set_title(f"site {site}: inflow of every subject", fontsize=8)
            ax.set_xlabel("t [s]")
        axes[0].set_ylabel("u [cm/s]")
        fig.tight_layout()
        save(fig, "doppler_cohort.png")
    # measured (prescribed) against simulated waveforms for up to 6 subjects
    shown = [k for k, r in ok.items() if "identifiable" in r.get("waveforms", {})][:6]
    if shown:
        fig, axes = plt.subplots(2, len(shown), figsize=(2.8 * len(shown), 5), squeeze=False)
        for j, sid in enumerate(shown):
            w = ok[sid]["waveforms"]["identifiable"]
            arm = w.get("arm_h-g")
            if arm:
                ax = axes[0][j]
                ax.plot(arm["t"], 100 * np.array(arm["proximal.u"]), label="h (measured)")
                ax.plot(arm["t"], 100 * np.array(arm["distal.u"]), label="g (simulated)")
                ax.set_title(sid, fontsize=8)
                ax.set_ylabel("u [cm/s]" if j == 0 else "")
                ax2 = axes[1][j]
                ax2.plot(arm["t"], np.array(arm["proximal.P"]) / MMHG, label="h")
                ax2.plot(arm["t"], np.array(arm["distal.P"]) / MMHG, label="g")
                ab = w.get("abdomen")
                if ab:
                    ax2.plot(ab["t"], np.array(ab["i.P"]) / MMHG, label="i (hepatic a.)")
                ax2.set_xlabel("t [s]")
                ax2.set_ylabel("P [mmHg]" if j == 0 else "")
        axes[0][0].legend(fontsize=6)
        axes[1][0].legend(fontsize=6)
        fig.suptitle("measured (prescribed) and simulated waveforms, identifiable chain",
                     fontsize=9)
        fig.tight_layout()
        save(fig, "waveforms.png")
    # parameter distributions
    fig, axes = plt.subplots(2, 3, figsize=(10, 5.5))
    for ax, p in zip(axes.flat, PARAMS):
        for chain, color in (("paper", "C1"), ("identifiable", "C0")):
            v = [(r.get(chain) or {}).get(p) for r in ok.values()]
            v = np.array([x for x in v if x is not None and math.isfinite(x) and x > 0])
            if v.size:
                ax.hist(np.log10(v), bins=12, alpha=0.6, color=color, label=chain)
        ax.set_xlabel(f"log10 {p} [{UNITS[p]}]", fontsize=8)
    if axes[0][0].get_legend_handles_labels()[0]:     # no histogram when no subject finished
        axes[0][0].legend(fontsize=7)
    fig.suptitle("parameter distributions" + (" (SYNTHETIC cohort)" if cohort.synthetic else ""),
                 fontsize=9)
    fig.tight_layout()
    save(fig, "parameters.png")
    # validation
    fig, ax = plt.subplots(figsize=(4.5, 4))
    for chain, m in (("paper", "o"), ("identifiable", "x")):
        co = [r[chain]["cardiac_output"] * 6e4 for r in ok.values() if r.get(chain)]
        vr = [r[chain]["venous_return"] * 6e4 for r in ok.values() if r.get(chain)]
        ax.plot(co, vr, m, label=chain, alpha=0.7)
    lim = ax.get_xlim()
    ax.plot(lim, lim, "k:", lw=0.8)
    ax.set_xlabel("cardiac output [l/min]")
    ax.set_ylabel("venous return [l/min]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save(fig, "validation.png")
    # twin recovery
    ok_twin = [c for c in twin or [] if c.get("status") != "failed"]
    if ok_twin:
        qs = list(ok_twin[0]["recovery"])
        fig, ax = plt.subplots(figsize=(7, 3.5))
        x = np.arange(len(qs))
        for k, c in enumerate(ok_twin):
            ei = [100 * (c["recovery"][q].get("error_identifiable") or 0) for q in qs]
            ep = [100 * (c["recovery"][q].get("error_paper") or np.nan) for q in qs]
            ax.plot(x + 0.05 * k, ei, "o", color="C0", label="identifiable" if k == 0 else None)
            ax.plot(x + 0.05 * k, ep, "s", color="C1", label="paper" if k == 0 else None)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xticks(x, qs, fontsize=8)
        ax.set_ylabel("relative error [%]")
        ax.set_yscale("symlog", linthresh=10)
        ax.legend(fontsize=7)
        ax.set_title("twin experiment: recovery of known parameters", fontsize=9)
        fig.tight_layout()
        save(fig, "twin.png")
    return paths
