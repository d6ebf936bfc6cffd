"""The physiological chain's outputs: tables and the report (written by the main process).

``DIR/physiological.csv`` (per subject: status, the parameters with their standard deviation
or ``fixed``, simulated against cuff pressures, the liver's flows, the held-out error, flags),
``DIR/sites.csv`` (per subject and reading: measured, simulated, fitted or held out),
``DIR/identifiability.csv`` (per subject and parameter: estimated or fixed, standard
deviation), ``DIR/twin.csv`` (with a truth file: per subject and estimated parameter) and
``DIR/report.md`` with ``DIR/figures/physiological_waveforms.png`` (brachial and root pressure
against the cuff, hepatic-artery flow, first six subjects). SI units in the CSV headers; the
report in clinical units.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.clinical.runner import atomic_write

from . import twin as twinmod
from .synthetic import read_truth, truth_path
from .validate import HELD_OUT

MMHG = 133.322387415
LMIN = 1e-3 / 60
PARAMS = ("s", "R_T", "C_T", "CO", "R_ha", "k_ha", "R_l", "R_pv")
UNITS = {"s": "1", "R_T": "Pa s/m^3", "C_T": "m^3/Pa", "CO": "m^3/s", "R_ha": "Pa s/m^3",
         "k_ha": "s", "R_l": "Pa s/m^3", "R_pv": "Pa s/m^3"}


def _csv(header, rows, comments) -> str:
    def cell(v):
        if v is None:
            return ""
        if isinstance(v, float):
            return f"{v:.6g}"
        return str(v).replace(",", ";")
    return "".join(f"# {c}\n" for c in comments) + ",".join(header) + "\n" + \
        "".join(",".join(cell(v) for v in r) + "\n" for r in rows)


def _done(records):
    return {k: r for k, r in records.items() if r.get("chain") == "physiological"}


def subject_rows(records):
    h = ["subject", "status"]
    for p in PARAMS:
        h += [f"{p} [{UNITS[p]}]", f"{p}_sd_ln"]
    h += ["SBP_sim [Pa]", "SBP_cuff [Pa]", "DBP_sim [Pa]", "DBP_cuff [Pa]", "Q_ha [m^3/s]",
          "Q_ha_min [m^3/s]", "RI_ha", "Q_pv [m^3/s]", "Q_liver [m^3/s]", "P_pv [Pa]",
          "P_min [Pa]", "P_max [Pa]", "c_aorta [m/s]", "heldout_median_abs_error",
          "simulations", "wall [s]", "flags", "notes"]
    rows = []
    for sid, r in records.items():
        if r.get("chain") != "physiological":
            rows.append([sid, r.get("status")] + [None] * (len(h) - 4) +
                        [r.get("error", ""), ""])
            continue
        row = [sid, r["status"]]
        for p in PARAMS:
            d = r["parameters"][p]
            row += [d["value"], d["sd_ln"] if d["status"] == "estimated" else "fixed"]
        s = r["sites"]
        lv = r["liver"]
        row += [s["SBP"]["simulated"], s["SBP"]["measured"], s["DBP"]["simulated"],
                s["DBP"]["measured"], lv["Q_a"], lv["Q_a_min"], lv["RI"], lv["Q_pv"],
                lv["total"], lv["P_pv"], r["pressure_range"][0], r["pressure_range"][1],
                r["wave_speed"]["descending_aorta"], r["held_out_median_abs_error"],
                r["simulations"], r.get("wall_s"), "; ".join(r["flags"]), "; ".join(r["notes"])]
        rows.append(row)
    return h, rows


def site_rows(records):
    h = ["subject", "reading", "measured [SI]", "simulated [SI]", "role", "relative_error"]
    rows = []
    for sid, r in _done(records).items():
        for k, d in r["sites"].items():
            role = "fitted" if d["fitted"] else ("held out" if k in HELD_OUT else "compared")
            m, s = d["measured"], d["simulated"]
            rows.append([sid, k, m, s, role, (s - m) / m if m else None])
        for k, d in r["held_out"].items():
            if k not in r["sites"]:
                rows.append([sid, k, d["measured"], d["predicted"], "held out", d["error"]])
    return h, rows


def identifiability_rows(records):
    h = ["subject", "parameter", "status", "sd_ln", "sd_ln_if_alone"]
    rows = []
    for sid, r in _done(records).items():
        for p, d in r["parameters"].items():
            rows.append([sid, p, d["status"], d.get("sd_ln"), d.get("sd_ln_if_estimated")])
    return h, rows


def write(out: Path, cohort, run, *, command: str = "") -> list[Path]:
    out = Path(out)
    records = {s.id: run.records[s.id] for s in cohort.subjects if s.id in run.records}
    label = "SYNTHETIC cohort (made-up subjects, not measurements of real people)" \
        if cohort.synthetic else "cohort as given by the user"
    comments = [f"cosim calibrate --chain physiological: {cohort.source} - {label}",
                "units in the header (SI)"]
    written = []
    for name, (h, rows) in (("physiological.csv", subject_rows(records)),
                            ("sites.csv", site_rows(records)),
                            ("identifiability.csv", identifiability_rows(records))):
        atomic_write(out / name, _csv(h, rows, comments))
        written.append(out / name)
    tp = truth_path(cohort.source)
    twin_rows, twin_sum = [], {}
    if tp.is_file():
        twin_rows = twinmod.compare(_done(records), read_truth(tp))
        twin_sum = twinmod.summary(twin_rows)
        h = ["subject", "parameter", "true [SI]", "estimated [SI]", "error", "sd_ln",
             "covered_95"]
        atomic_write(out / "twin.csv", _csv(h, [[r[k] for k in ("subject", "parameter", "true",
                                                              "estimated", "error", "sd_ln",
                                                              "covered")] for r in twin_rows],
                                            comments + [f"truth: {tp.name}"]))
        written.append(out / "twin.csv")
    fig = waveform_figure(out / "figures" / "physiological_waveforms.png", records)
    if fig is not None:
        written.append(fig)
    atomic_write(out / "report.md", markdown(cohort, records, run, label, command, twin_sum,
                                             tp if tp.is_file() else None,
                                             fig.relative_to(out) if fig is not None else None))
    written.append(out / "report.md")
    return written


def cohort_figures(records) -> dict:
    """The issue's acceptance figures over the calibrated subjects."""
    done = _done(records)
    n = len(done)
    sbp = [abs(r["sites"]["SBP"]["simulated"] - r["sites"]["SBP"]["measured"]) / MMHG
           for r in done.values()]
    dbp = [abs(r["sites"]["DBP"]["simulated"] - r["sites"]["DBP"]["measured"]) / MMHG
           for r in done.values()]
    within = sum(1 for a, b in zip(sbp, dbp) if a <= 5 and b <= 5)
    p_ok = sum(1 for r in done.values()
               if 40 * MMHG <= r["pressure_range"][0] and r["pressure_range"][1] <= 200 * MMHG)
    ha_ok = sum(1 for r in done.values() if r["liver"]["Q_a_min"] > 0
                and 0.55 <= r["liver"]["RI"] <= 0.8 and 0.8 * LMIN <= r["liver"]["total"] <= 1.6 * LMIN)
    errs = [abs(d["error"]) for r in done.values() for d in r["held_out"].values()]
    return {"n": n, "sbp_dbp_within_5": within, "pressures_in_range": p_ok,
            "liver_ok": ha_ok, "flagged": sum(1 for r in done.values() if r["flags"]),
            "heldout_median": float(np.median(errs)) if errs else None,
            "heldout_n": len(errs),
            "median_sbp_err": float(np.median(sbp)) if sbp else None,
            "median_dbp_err": float(np.median(dbp)) if dbp else None}


def waveform_figure(path: Path, records, n: int = 6) -> Path | None:
    """The first ``n`` calibrated subjects' last cycle: brachial pressure against the cuff's
    SBP and DBP, aortic-root pressure, and the hepatic-artery flow (forward all cycle?)."""
    import io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in _done(records).values() if "waveforms" in r][:n]
    if not done:
        return None
    fig, axes = plt.subplots(2, len(done), figsize=(3.0 * len(done), 5.2), squeeze=False)
    for j, r in enumerate(done):
        w, s = r["waveforms"], r["sites"]
        t = np.array(w["t"])
        ax = axes[0, j]
        ax.plot(t, np.array(w["site:d.P"]) / MMHG, label="brachial (sim)")
        ax.plot(t, np.array(w["site:root.P"]) / MMHG, lw=0.8, label="aortic root (sim)")
        for k in ("SBP", "DBP"):
            ax.axhline(s[k]["measured"] / MMHG, color="k", ls=":", lw=0.8)
        ax.set_title(f"{r['subject']} ({r['status']})", fontsize=9)
        ax.set_ylabel("pressure [mmHg]" if j == 0 else "")
        ax = axes[1, j]
        ax.plot(t, np.array(w["site:ha.Q"]) * 6e7, color="C2")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("hepatic-artery flow [ml/min]" if j == 0 else "")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    atomic_write(path, buf.getvalue())
    return path


def markdown(cohort, records, run, label, command, twin_sum, truth, figure=None) -> str:
    done = _done(records)
    failed = {k: r for k, r in records.items() if r.get("status") == "failed"}
    f = cohort_figures(records)
    L = [f"# Calibration report (physiological chain): {Path(cohort.source).name}", "",
         f"**{label}.**", ""]
    if command:
        L += [f"Command: `{command}`", ""]
    L += [f"{len(done)} subject(s) calibrated, {f['flagged']} flagged by the plausibility "
          f"guard, {len(failed)} failed, {len(cohort.errors)} rejected; "
          f"{run.computed} computed, {run.reused} reused, {run.wall:.1f} s on {run.workers} "
          f"worker(s). Method: `docs/clinical.md`.", ""]
    if f["n"]:
        hm = f["heldout_median"]
        L += ["## Cohort", "",
              "| figure | value | target |", "| --- | --- | --- |",
              f"| brachial SBP and DBP within 5 mmHg of the cuff | {f['sbp_dbp_within_5']}/{f['n']} | >= 90 % |",
              f"| median abs. SBP / DBP error | {f['median_sbp_err']:.2f} / {f['median_dbp_err']:.2f} mmHg | |",
              f"| every pressure 40-200 mmHg | {f['pressures_in_range']}/{f['n']} | all |",
              f"| hepatic artery forward all cycle, RI 0.55-0.8, liver 0.8-1.6 L/min | {f['liver_ok']}/{f['n']} | all |",
              "| held-out readings: median abs. relative error (headline) | "
              + (f"{100 * hm:.1f} % ({f['heldout_n']} readings)" if hm is not None else "none measured")
              + " | <= 10 % |", ""]
        L += ["Held-out readings (never fitted, predicted): " + ", ".join(HELD_OUT) +
              ". The paper's MRE (venous return against cardiac output) is not a test of the "
              "estimates: for a periodic liver circuit it is zero by construction (ERRATA 16); "
              "the liver FMU's volume balance is given per subject below.", ""]
    if twin_sum:
        L += ["## Twin experiment", "",
              f"Truth: `{truth.name}` (the forward model's parameters; noise "
              "`cosim/clinical/physiological/noise.py`). Parameters reported as estimated:", "",
              "| parameter | subjects | median error | median abs. error | 95 % coverage | target met |",
              "| --- | --- | --- | --- | --- | --- |"]
        for p, d in twin_sum.items():
            L.append(f"| {p} | {d['n']} | {100 * d['median_error']:+.1f} % | "
                     f"{100 * d['median_abs_error']:.1f} % | {100 * d['coverage']:.0f} % | "
                     f"{'yes' if d['passes'] else 'no'} |")
        fx = twinmod.fixed_counts(done)
        if fx:
            L += ["", "Fixed at population values (not identifiable from these readings, so not "
                  "estimated and not in the table): " +
                  ", ".join(f"`{k}` in {n} of {len(done)}" for k, n in fx.items()) + "."]
        L.append("")
    if figure is not None:
        L += [f"![brachial and aortic-root pressure (dotted: cuff), hepatic-artery flow]"
              f"({figure})", ""]
    L += ["## Subjects", "",
          "| subject | status | SBP/DBP sim (cuff) mmHg | s | R_T | C_T | R_ha | HA flow ml/min (min) | RI | liver L/min | P_pv mmHg | held-out err | FMU balance |",
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]

    def par(r, p, fmt):
        d = r["parameters"][p]
        v = fmt.format(d["value"])
        return v + (f" +-{100 * d['sd_ln']:.0f}%" if d["status"] == "estimated" else " (fixed)")
    for sid, r in records.items():
        if r.get("chain") != "physiological":
            L.append(f"| {sid} | {r.get('status')} | {r.get('error', '')[:80]} |" + " |" * 11)
            continue
        s, lv = r["sites"], r["liver"]
        he = r["held_out_median_abs_error"]
        bal = lv["fmu"].get("balance")
        L.append(
            f"| {sid} | {r['status']} | {s['SBP']['simulated'] / MMHG:.0f}/"
            f"{s['DBP']['simulated'] / MMHG:.0f} ({s['SBP']['measured'] / MMHG:.0f}/"
            f"{s['DBP']['measured'] / MMHG:.0f}) | {par(r, 's', '{:.2f}')} | "
            f"{par(r, 'R_T', '{:.3g}')} | {par(r, 'C_T', '{:.3g}')} | {par(r, 'R_ha', '{:.3g}')} | "
            f"{lv['Q_a'] / LMIN * 1e3:.0f} ({lv['Q_a_min'] / LMIN * 1e3:.0f}) | {lv['RI']:.2f} | "
            f"{lv['total'] / LMIN:.2f} | {lv['P_pv'] / MMHG:.1f} | "
            f"{'' if he is None else f'{100 * he:.0f} %'} | "
            f"{'' if bal is None else f'{bal:.1e}'} |")
    L.append("")
    flagged = {k: r for k, r in done.items() if r["flags"]}
    if flagged or failed or cohort.errors:
        L += ["## Flags, failures, rejections", ""]
        for k, r in flagged.items():
            L.append(f"* **{k}** flagged: " + "; ".join(r["flags"]))
        for k, r in failed.items():
            L.append(f"* **{k}** failed: {r.get('error', '').splitlines()[0]}")
        for k, msg in cohort.errors.items():
            L.append(f"* **{k}** rejected: {msg}")
        L.append("")
    notes = {k: r["notes"] for k, r in done.items() if r["notes"]}
    if notes:
        L += ["## Notes (readings substituted or not used)", ""]
        for k, n in notes.items():
            L.append(f"* {k}: " + "; ".join(n))
        L.append("")
    return "\n".join(L)
