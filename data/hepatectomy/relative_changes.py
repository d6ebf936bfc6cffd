"""Writes ``relative_changes.csv`` from ``measurements.csv``: the measured relative changes
after resection, 100 (after - before) / before [%], of the quantities the closed-loop
hepatectomy shows, for ``cosim compare --measured`` (docs/hepatectomy.md).

* rows printed as a ``% change`` are taken as printed, with their ``sd_or_range``;
* a value after resection (``resection_percent`` > 0, not a treatment arm) is paired with the
  same study's value of the same quantity before resection (``resection_percent`` 0; if the
  study has several, the one whose condition ends as the after-row's, e.g. ``before_H90`` with
  ``after_H90``, else the first); no SD is derived for these (the pairing of the animals is not
  in the abstracts).

Only animal resections with a stated percentage (pig, rat); the human rows are thresholds or
portal-vein clamping, and wang2005 is a transplantation. Each output row names its source rows.
"""

from __future__ import annotations

import csv
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: measured quantity -> the ``cosim compare --show`` name of the closed-loop scenarios
QUANTITIES = {
    "portal_pressure": "liver.P_pv",
    "portal_flow_total": "liver.Q_pv",
    "portal_flow_per_mass": "liver.q_pv",
    "hepatic_artery_flow": "liver.Q_a",
    "central_venous_pressure": "heart.P_ra",
}
SPECIES = ("pig", "rat")
TREATMENTS = ("terlipressin", "shunt", "somatostatin")
COLUMNS = ("quantity", "x", "change_percent", "sd_percent", "label", "derived_from")


def _label(row) -> str:
    study = row["study"]
    return f"{study} ({row['species']})"


def rows() -> list[dict]:
    with open(HERE / "measurements.csv", newline="") as f:
        data = list(csv.DictReader(f))
    out = []
    for row in data:
        if (row["quantity"] not in QUANTITIES or row["species"] not in SPECIES
                or not row["resection_percent"] or float(row["resection_percent"]) == 0
                or any(t in row["condition"] for t in TREATMENTS)):
            continue
        base = {"quantity": QUANTITIES[row["quantity"]], "x": row["resection_percent"],
                "label": _label(row)}
        if row["unit"] == "% change":
            out.append({**base, "change_percent": row["value"], "sd_percent": row["sd_or_range"],
                        "derived_from": f"{row['study']} {row['condition']} (as printed)"})
            continue
        before = [r for r in data if r["study"] == row["study"]
                  and r["quantity"] == row["quantity"] and r["resection_percent"] == "0"]
        if not before:
            continue
        suffix = row["condition"].split("_", 1)[-1]
        match = [r for r in before if r["condition"].split("_", 1)[-1] == suffix] or before
        b = match[0]
        if b["unit"] != row["unit"]:
            raise SystemExit(f"{row['study']}: units {b['unit']} and {row['unit']} differ")
        change = 100.0 * (float(row["value"]) / float(b["value"]) - 1.0)
        out.append({**base, "change_percent": f"{change:.4g}", "sd_percent": "",
                    "derived_from": f"{row['study']} {b['condition']} {b['value']} -> "
                                    f"{row['condition']} {row['value']} {row['unit']}"})
    return out


def write(path: Path = HERE / "relative_changes.csv") -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows())


if __name__ == "__main__":
    write()
