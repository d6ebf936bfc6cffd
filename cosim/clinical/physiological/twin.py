"""The twin experiment of the physiological chain: a forward-model cohort with known truth.

The cohort of :mod:`.synthetic` comes with a truth file (``<cohort>_truth.csv``); when it is
next to the cohort file, every parameter that a subject's calibration reports as *estimated*
is compared with its true value: relative error ``est / true - 1`` and whether the 95 %
interval ``exp(ln est +- 1.96 sd_ln)`` covers the truth. Per parameter over the cohort: the
median error (bias), the median absolute error and the coverage. Targets (the issue's):
``|median error| <= 5 %`` and coverage ``>= 90 %``, on at least 20 subjects.
"""
from __future__ import annotations

import math

import numpy as np

Z95 = 1.959963984540054


def compare(records: dict, truth: dict) -> list[dict]:
    """One row per (subject, estimated parameter)."""
    rows = []
    for sid, rec in records.items():
        t = truth.get(sid)
        if t is None or "parameters" not in rec:
            continue
        for name, d in rec["parameters"].items():
            if d.get("status") != "estimated" or name not in t:
                continue
            est, true, sd = d["value"], t[name], d["sd_ln"]
            rows.append({"subject": sid, "parameter": name, "true": true, "estimated": est,
                         "error": est / true - 1, "sd_ln": sd,
                         "covered": abs(math.log(est / true)) <= Z95 * sd})
    return rows


def summary(rows: list[dict]) -> dict:
    """parameter -> {n, median_error, median_abs_error, coverage, passes}."""
    out = {}
    for name in dict.fromkeys(r["parameter"] for r in rows):
        e = np.array([r["error"] for r in rows if r["parameter"] == name])
        c = np.array([r["covered"] for r in rows if r["parameter"] == name])
        med = float(np.median(e))
        out[name] = {"n": int(len(e)), "median_error": med,
                     "median_abs_error": float(np.median(np.abs(e))),
                     "coverage": float(c.mean()),
                     "passes": bool(abs(med) <= 0.05 and c.mean() >= 0.9 and len(e) >= 20)}
    return out


def fixed_counts(records: dict) -> dict:
    """parameter -> number of subjects in which it was fixed (not identifiable), for the
    parameters fixed in at least one subject: reported beside the twin table, never in it."""
    out = {}
    for rec in records.values():
        for name, d in rec.get("parameters", {}).items():
            if d.get("status") == "fixed":
                out[name] = out.get(name, 0) + 1
    return out
