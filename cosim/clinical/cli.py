"""``cosim calibrate COHORT --out DIR``: the command-line entry of the clinical pipeline."""
from __future__ import annotations

import re
import sys
import time
from dataclasses import replace
from pathlib import Path

from cosim.core.errors import InputError

_ADDRESS = re.compile(r"^(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+)"
                      r":(?P<port>\d+)$")
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def check_scheduler(address: str) -> str:
    """A Dask scheduler address, ``[tcp|tls|ws|wss|ucx://]host:port``, checked before anything
    runs (Dask itself fails on a malformed one with a ValueError, or waits 10 s and times out)."""
    allowed = "tcp://host:port, e.g. tcp://10.0.0.5:8786 (or tls://, ws://, wss://, ucx://)"
    m = _ADDRESS.match(address.strip())
    if m is None:
        raise InputError("not a scheduler address (host and port are needed)",
                         key="--scheduler", value=address, allowed=allowed)
    if m["scheme"] is not None and m["scheme"] not in SCHEMES:
        raise InputError(f"unknown protocol {m['scheme']!r}", key="--scheduler", value=address,
                         allowed=allowed)
    if not 1 <= int(m["port"]) <= 65535:
        raise InputError("the port must be 1-65535", key="--scheduler", value=address,
                         allowed=allowed)
    return address.strip()


def add_parser(sub) -> None:
    p = sub.add_parser("calibrate", help="calibrate a cohort file: the physiological chain "
                       "(default) or the paper's Algorithms 1-3 (--chain paper)")
    p.add_argument("cohort", help="cohort file (CSV, docs/clinical.md)")
    p.add_argument("--out", required=True, help="output folder (created; resumable)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None,
                   help="address of a Dask scheduler (tcp://host:8786) to run the subjects on")
    p.add_argument("--subjects", default=None,
                   help="comma-separated subject ids (default: all)")
    p.add_argument("--twin", type=int, default=3,
                   help="twin-experiment cases to run with the cohort (default 3; 0: none)")
    p.add_argument("--liver-set", default=None, choices=("LiverPhysiological", "LiverPaper"),
                   help="compliance and lobe masses of the liver (default LiverPhysiological)")
    p.add_argument("--ssp", default=None,
                   help="export the calibrated liver of these subjects (comma-separated ids, "
                        "or 'all') as SSP 1.0 archives DIR/ssp/<id>.ssp")
    p.add_argument("--chain", default="physiological", choices=("physiological", "paper"),
                   help="physiological (default: docs/clinical.md) or the paper's "
                        "Algorithms 1-3 as printed (docs/clinical.md)")
    p.add_argument("--quiet", action="store_true", help="no progress on the terminal")
    p.set_defaults(func=cmd_calibrate)


def cmd_calibrate(args) -> int:
    # lazy: cosim.cli imports this module for its parser; only `cosim calibrate` loads the
    # pipeline (numpy, the kernels, fmpy: tests/app/test_startup_imports.py)
    from . import cohort as coh
    from .config import Config
    from .report import mre, write_report
    from .twin import default_cases

    say = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    if args.twin < 0:
        raise InputError("must be 0 (no twin experiment) or more", key="--twin",
                         value=args.twin, allowed="0, 1, 2, ... cases")
    if args.workers is not None and args.workers < 1:
        raise InputError("must be at least 1", key="--workers", value=args.workers)
    scheduler = check_scheduler(args.scheduler) if args.scheduler is not None else None
    cohort = coh.load(args.cohort)
    if args.subjects:
        wanted = [s.strip() for s in args.subjects.split(",") if s.strip()]
        known = {s.id for s in cohort.subjects} | set(cohort.errors)
        for w in wanted:
            if w not in known:
                raise InputError("no such subject in the cohort", key="--subjects", value=w,
                                 allowed=", ".join(sorted(known)))
        cohort.subjects = [s for s in cohort.subjects if s.id in wanted]
        cohort.errors = {k: v for k, v in cohort.errors.items() if k in wanted}
    cfg = Config()
    if args.liver_set:
        cfg = replace(cfg, liver_set=args.liver_set)
    if args.ssp:
        ssp_ids(cohort, args.ssp)        # an unknown subject is refused before the calibration
    label = " (SYNTHETIC)" if cohort.synthetic else ""
    say(f"cosim calibrate: {len(cohort.subjects)} subject(s) from {args.cohort}{label}")
    for sid, msg in cohort.errors.items():
        say(f"  rejected {sid}: {msg}")
    if args.chain == "physiological":
        return _physiological(args, cohort, cfg, say, scheduler)
    twin = default_cases(cohort, cfg, args.twin) if args.twin > 0 else []
    t0 = time.perf_counter()
    run = _run_or_report_interrupt(args, cohort, cfg, say, scheduler, twin_cases=twin)
    if isinstance(run, int):
        return run
    command = _command_line()
    write_report(args.out, cohort, run, cfg, command=command)
    if args.ssp:
        export_ssp(Path(args.out), cohort, run, cfg, args.ssp, say)
    wall = time.perf_counter() - t0
    failed = [k for k, r in run.records.items() if r.get("status") == "failed"]
    for k in failed:
        say(f"  failed {k}: {run.records[k].get('error', '').splitlines()[0]}")
    m_p, _ = mre(run.records, "paper")
    m_i, _ = mre(run.records, "identifiable")
    say(f"MRE (venous return vs cardiac output): paper chain {100 * m_p:.3g} %, identifiable "
        f"chain {100 * m_i:.3g} %")
    say(f"wrote {args.out}/parameters.csv, validation.csv, report.md; {wall:.1f} s")
    return 1 if failed or cohort.errors else 0


def _physiological(args, cohort, cfg, say, scheduler) -> int:
    """``--chain physiological``: the subjects, then the chain's tables and report (its twin
    experiment is the cohort's truth file, when there is one)."""
    # lazy: the kernels and fmpy, only for `cosim calibrate` (tests/app/test_startup_imports.py)
    from .physiological.report import cohort_figures, write

    t0 = time.perf_counter()
    run = _run_or_report_interrupt(args, cohort, cfg, say, scheduler, chain="physiological")
    if isinstance(run, int):
        return run
    command = _command_line()
    write(args.out, cohort, run, command=command)
    if args.ssp:
        export_ssp(Path(args.out), cohort, run, cfg, args.ssp, say)
    failed = [k for k, r in run.records.items() if r.get("status") == "failed"]
    for k in failed:
        say(f"  failed {k}: {run.records[k].get('error', '').splitlines()[0]}")
    f = cohort_figures(run.records)
    if f["n"]:
        hm = f["heldout_median"]
        say(f"physiological chain: {f['n']} calibrated, {f['flagged']} flagged; SBP and DBP "
            f"within 5 mmHg of the cuff: {f['sbp_dbp_within_5']}/{f['n']}; held-out readings: "
            + ("none" if hm is None else f"median error {100 * hm:.1f} %"))
    say(f"wrote {args.out}/physiological.csv, sites.csv, report.md; "
        f"{time.perf_counter() - t0:.1f} s")
    return 1 if failed or cohort.errors else 0


def ssp_ids(cohort, which: str) -> list[str]:
    """The subjects ``--ssp`` names (comma-separated ids, or 'all'), each checked against the
    cohort (InputError naming the first unknown one)."""
    known = [s.id for s in cohort.subjects]
    if which.strip() == "all":
        return known
    ids = [w.strip() for w in which.split(",") if w.strip()]
    if not ids:
        raise InputError("no subject given", key="--ssp", value=which,
                         allowed="comma-separated subject ids, or 'all'")
    for sid in ids:
        if sid not in known:
            raise InputError("no such subject in the cohort (or it was left out by --subjects "
                             "or rejected)", key="--ssp", value=sid,
                             allowed="all, or " + ", ".join(known[:20])
                             + (" ..." if len(known) > 20 else ""))
    return ids


def export_ssp(out: Path, cohort, run, cfg, which: str, say) -> list[Path]:
    """SSP archives of the calibrated livers: the setting the physiological chain ran the liver
    FMU with, or the paper's (its identifiable chain, else the paper chain)."""
    # lazy: numpy and fmpy, only for `cosim calibrate --ssp` (tests/app/test_startup_imports.py)
    from cosim.lumped import parameter_sets
    from .ssp import export_liver, liver_values, values_from_setting

    ids = ssp_ids(cohort, which)
    base = dict(parameter_sets.get(cfg.liver_set).parameters)
    paths = []
    for sid in ids:
        rec = run.records.get(sid)
        if rec is None:
            raise InputError("no such subject in the cohort", key="--ssp", value=sid)
        if rec.get("chain") == "physiological":
            fmu = (rec.get("liver") or {}).get("fmu") or {}
            if "setting" not in fmu:
                why = fmu.get("error") or ("its record predates the SSP export: remove "
                                           f"{out}/subjects/{sid}.json and rerun to recompute it"
                                           if fmu else rec.get("status"))
                say(f"  no SSP for {sid}: it has no calibrated liver ({why})")
                continue
            values = values_from_setting(fmu["setting"], base,
                                         source=f"{out}/subjects/{sid}.json")
        else:
            chain = rec.get("identifiable") or rec.get("paper")
            if not chain:
                say(f"  no SSP for {sid}: it has no calibrated liver ({rec.get('status')})")
                continue
            values = liver_values(chain, cfg, base)
        paths.append(export_liver(out / "ssp" / f"{sid}.ssp", values, name=sid))
    if paths:
        say(f"wrote {len(paths)} SSP archive(s) to {out}/ssp/")
    return paths


def _run_or_report_interrupt(args, cohort, cfg, say, scheduler, **kw):
    """The cohort run of either chain; on SIGINT/SIGTERM, the message and the exit code (an
    int) instead: the finished subjects are kept, no report is written."""
    # lazy: only `cosim calibrate` needs the cohort runner; keeps every cosim start-up short
    from .runner import CohortInterrupted, run_cohort
    try:
        return run_cohort(cohort, Path(args.out), cfg, workers=args.workers,
                          scheduler=scheduler, progress=say, **kw)
    except CohortInterrupted as err:
        print(f"cosim: {err}: {err.kept} finished subject(s) kept in {args.out}/subjects/; "
              "rerun the same command to compute the rest (no report written)",
              file=sys.stderr)
        return err.exit_code


def _command_line() -> str:
    """The ``cosim calibrate ...`` command of this process, for the report ("" otherwise)."""
    if len(sys.argv) > 1 and sys.argv[1] == "calibrate":
        return "cosim calibrate " + " ".join(sys.argv[2:])
    return ""
