"""Every documented command is a test: each fenced shell (``sh``, ``bash``, ``console``,
``shell``) and ``python`` block of ``README.md``, ``docs/*.md``, ``scenarios/**/README.md`` and
``data/**/README.md`` is run here.

Shell blocks run through ``bash`` (``set -euo pipefail``) in a temporary copy of the checkout's
``scenarios/`` and ``data/`` (``fmus/`` linked), where ``.venv/bin/cosim`` and
``.venv/bin/python`` are the current interpreter's ``cosim`` and ``python``; so a block writes
its ``out/...`` into the copy, never into the checkout. Python blocks run with the current
interpreter, in the same kind of copy (or, for the README's ``example.py``, saved in a folder
of its own beside a folder named ``cosim``, with ``-P`` as the README says).

Every block needs an entry in :data:`ENTRIES`, keyed by its file and a phrase of its text: how
it runs, the small overrides that keep it short (a smaller cohort, one cycle), and the lines
or blocks that cannot run here, each with the reason and the check made instead. A block
without an entry fails (so does an entry whose block is gone), and a bare fenced block that
holds a command fails too (label it ``sh``).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pytest

REPO = Path(__file__).resolve().parents[2]
SHELL = {"sh", "bash", "console", "shell"}
PYTHON = {"python", "py", "python3"}
COMMAND_LINE = re.compile(r"^\s*(\$ |\.venv/bin/|cosim |make |python3? )")


def doc_files() -> list[Path]:
    return sorted({REPO / "README.md", *(REPO / "docs").glob("*.md"),
                   *(REPO / "scenarios").rglob("README.md"), *(REPO / "data").rglob("README.md")})


@dataclass(frozen=True)
class Block:
    file: str        # relative to the checkout
    line: int        # of the opening fence
    lang: str
    text: str

    @property
    def id(self) -> str:
        return f"{self.file}:{self.line}"


_FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*([^\s`]*)")


def collect() -> list[Block]:
    """Every fenced block of the documentation (its text dedented by the fence's indent)."""
    blocks = []
    for path in doc_files():
        lines = path.read_text(encoding="utf-8").splitlines()
        k = 0
        while k < len(lines):
            m = _FENCE.match(lines[k])
            if not m:
                k += 1
                continue
            indent, fence, lang = len(m.group(1)), m.group(2), m.group(3).lower()
            body, j = [], k + 1
            while j < len(lines) and not lines[j].strip().startswith(fence):
                body.append(lines[j][indent:] if lines[j][:indent].strip() == "" else lines[j])
                j += 1
            blocks.append(Block(str(path.relative_to(REPO)), k + 1, lang, "\n".join(body) + "\n"))
            k = j + 1
    return blocks


BLOCKS = collect()
RUN = [b for b in BLOCKS if b.lang in SHELL | PYTHON]


# -- the work folder: a copy of what the documented commands read -------------------------
def workspace(tmp: Path) -> Path:
    """A temporary copy of the checkout's ``scenarios/`` and ``data/`` (``fmus/`` linked), with
    ``.venv/bin/cosim`` and ``.venv/bin/python`` running the current interpreter."""
    work = tmp / "checkout"
    work.mkdir()
    for name in ("scenarios", "data"):
        shutil.copytree(REPO / name, work / name)
    (work / "fmus").symlink_to(REPO / "fmus")
    bin_ = work / ".venv" / "bin"
    bin_.mkdir(parents=True)
    for name, cmd in (("cosim", f'"{sys.executable}" -m cosim.cli'),
                      ("python", f'"{sys.executable}"')):
        (bin_ / name).write_text(f'#!/bin/sh\nexec {cmd} "$@"\n')
        (bin_ / name).chmod(0o755)
    return work


def _env() -> dict:
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": str(REPO) + (os.pathsep + path if path else ""),
            "MPLBACKEND": "Agg"}


def cosim(*args, cwd=REPO) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd,
                          env=_env(), capture_output=True, text=True, timeout=300)


# -- overrides and checks ----------------------------------------------------------------
def one_subject(name: str = "MY_COHORT.csv", subjects=("SYN01",)) -> Callable[[Path], None]:
    """The bundled synthetic cohort cut to ``subjects``, as ``name`` in the copy."""
    def prepare(work: Path):
        lines = (REPO / "data" / "cohort" / "synthetic_cohort.csv").read_text().splitlines()
        keep = [ln for ln in lines if ln.startswith(("#", "subject"))
                or ln.split(",")[0] in subjects]
        (work / name).write_text("\n".join(keep) + "\n")
    return prepare


def tiny_scenario(name: str = "SCENARIO.yaml") -> Callable[[Path], None]:
    """tests/tiny_scenario.py's scenario (one 20-cell artery, 2 cycles) as ``name``."""
    def prepare(work: Path):
        import yaml
        from tiny_scenario import TINY, write_inflow
        write_inflow(work)
        (work / name).write_text(yaml.safe_dump(TINY, sort_keys=False))
    return prepare


def help_lists(command: str, *options: str):
    out = cosim(command, "--help")
    assert out.returncode == 0, out.stderr
    for o in options:
        assert o in out.stdout, f"cosim {command} --help does not list {o}"


def check_make_targets(work: Path):
    """``make -n`` (prints, runs nothing) shows what ``make run`` and ``make test`` do."""
    out = subprocess.run(["make", "-n", "-C", str(REPO), "run", "test"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert ".venv/bin/cosim calibrate data/cohort/physiological_cohort.csv --out out/calibration" \
        in out.stdout
    assert ".venv/bin/python -m pytest" in out.stdout
    from cosim.clinical import cohort
    from cosim.clinical.physiological.synthetic import read_truth, truth_path
    bundled = REPO / "data" / "cohort" / "physiological_cohort.csv"
    c = cohort.load(bundled)
    assert len(c.subjects) == 33 and c.synthetic and not c.errors
    assert sorted(read_truth(truth_path(bundled))) == sorted(s.id for s in c.subjects)


def check_scheduler_option(work: Path):
    from cosim.clinical.cli import check_scheduler
    help_lists("calibrate", "--scheduler")
    assert check_scheduler("tcp://host:8786") == "tcp://host:8786"


def check_build_fmus(work: Path):
    help_lists("build-fmus", "--out")
    assert (REPO / "fmus" / "manifest.json").is_file()


def check_benchmark(work: Path):
    help_lists("benchmark", "--quick")
    assert (REPO / "benchmarks" / "__main__.py").is_file()


def summary(folder: Path) -> dict:
    import json
    return json.loads((folder / "summary.json").read_text())


def files_of_use(work: Path, out):
    """The four runs wrote their files; the comparison, into the same folder, replaced them
    (a folder holds one command's files)."""
    assert out.stderr.count("wrote ") == 5, out.stderr[-3000:]
    table = (work / "out" / "use" / "comparison.md").read_text()
    assert "liver.Q_pv" in table and "hepatic_artery@x4:P" in table
    assert {p.name for p in (work / "out" / "use").iterdir()} == {
        "comparison.csv", "comparison.md", "comparison.png", ".cosim-run.json"}


def calibrated(*names):
    def check(work: Path, out):
        for n in names:
            assert (work / n).is_file(), f"{n} missing:\n{out.stderr[-2000:]}"
    return check


def model_error_cohort_of_one(work: Path, out):
    """The block's generator ran (with --n 1: one subject now in the copy's cohort) and its
    calibration wrote the report."""
    rows = [ln for ln in (work / "data/cohort/model_error_cohort.csv").read_text().splitlines()
            if ln.strip() and not ln.startswith("#")]
    assert len(rows) == 2, rows[:3]          # the header and the one subject
    calibrated("out/model_error/physiological.csv", "out/model_error/report.md")(work, out)


def same_first_subject(name: str):
    """The regenerated cohort (in the copy, ``--n 1``) starts with the bundled one's header and
    first subject (the checkout's file; comment lines, which count the subjects, aside)."""
    def rows(path: Path) -> list[str]:
        return [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]

    def check(work: Path, out):
        made, bundled = rows(work / "data/cohort" / name), rows(REPO / "data/cohort" / name)
        assert len(made) == 2 and made == bundled[:2], (made[:2], bundled[:2])
    return check


def same_file(name: str):
    def check(work: Path, out):
        assert (work / name).read_bytes() == (REPO / name).read_bytes(), f"{name} differs"
    return check


def hepatectomy_table(work: Path, out):
    table = (work / "out" / "hepatectomy" / "comparison.md").read_text()
    rows = [ln for ln in table.splitlines() if ln.startswith("| ") and "[" in ln]
    assert len(rows) == 5, table
    # the changes docs/components.md quotes
    for quantity, changes in (("hepatic_artery@x4:Q", ("-58", "-89")),
                              ("liver.Q_pv", ("-60", "-90"))):
        row = next(r for r in rows if r.startswith(f"| {quantity} "))
        for c in changes:
            assert f"{c}." in row, row
    assert {p.name for p in (work / "out" / "hepatectomy").iterdir()} == {
        "comparison.csv", "comparison.md", "comparison.png", ".cosim-run.json"}


def short_closed_loops(*names, cycles: int = 3) -> Callable[[Path], None]:
    """The closed-loop scenarios ``names`` (under scenarios/) of the copy cut to ``cycles``
    cycles (a cycle of the 25-vessel loop takes seconds)."""
    def prepare(work: Path):
        for name in names:
            path = work / "scenarios" / name
            text = re.sub(r"max_cycles: \d+", f"max_cycles: {cycles}", path.read_text())
            path.write_text(text)
    return prepare


def hepatectomy_closed_loop(work: Path, out):
    folder = work / "out" / "hepatectomy_closed_loop"
    assert {p.name for p in folder.iterdir()} == {
        "comparison.csv", "comparison.md", "comparison.png", "comparison_versus.png",
        ".cosim-run.json"}
    table = (folder / "comparison.md").read_text()
    rows = [ln for ln in table.splitlines() if ln.startswith("| ") and "[" in ln]
    assert len(rows) == 7, table
    assert "| liver.q_pv [ml/min/g] |" in table and "closed_loop_resected_90" in table


def printed(*words):
    def check(work: Path, out):
        for w in words:
            assert w in out.stdout, out.stdout + out.stderr
    return check


def periodic_ibif(work: Path, out):
    s = summary(work / "out" / "ibif")
    assert s["status"] in ("ok", "no_periodic_state") and s["network"]["vessels"] == 3


def import_times(work: Path, out):
    """docs/solver.md's `python -X importtime` of a cca run: the top lines printed, numba's
    among them, and none of what such a run must not import (tests/app/test_startup_imports.py)."""
    top = [ln for ln in out.stdout.splitlines() if ln.startswith("import time:")]
    assert len(top) == 12 and any(ln.endswith("| numba") or ln.endswith("| cosim.app.warmup")
                                  for ln in top), out.stdout
    assert (work / "out" / "cca" / "summary.json").is_file()
    modules = {ln.rsplit("|", 1)[-1].strip()
               for ln in (work / "importtime.txt").read_text().splitlines() if "|" in ln}
    assert "numba" in modules and not modules & {"matplotlib", "pydantic", "scipy.sparse",
                                                 "pint", "numba.np.arraymath"}, sorted(modules)


@dataclass(frozen=True)
class Instead:
    """A line of a block that cannot run here: removed from the script, checked otherwise."""
    phrase: str
    reason: str
    check: Callable[[Path], None]


@dataclass(frozen=True)
class Entry:
    file: str
    phrase: str                      # a phrase of the block's text that names it
    how: str = "run"                 # "run" | "elsewhere" (python, own folder, -P) | "not_here"
    edits: tuple = ()                # (regex, replacement) overrides of the block's text
    prepare: Callable | None = None  # overrides in the copy (shorter runs, inputs)
    instead: tuple = ()              # lines that cannot run here
    check: Callable | None = None    # after the run: (work, completed process)
    reason: str = ""                 # how == "not_here": why, and check(work) is made instead


RCR_LIVER = ("scenarios/paper_abdominal_aorta_liver.yaml",
             "scenarios/hepatectomy/one_lobe_resected.yaml")

ENTRIES = (
    Entry("README.md", "make run     # set up", how="not_here",
          reason="`make run` is the whole set-up (apt-get, venv, FMU build) and a 33-subject "
                 "calibration; `make test` runs this suite itself. `make -n` shows both "
                 "recipes; the calibration command runs below (docs/clinical.md) on a subset",
          check=check_make_targets),
    Entry("README.md", "--scheduler tcp://host:8786   # Dask cluster",
          prepare=one_subject(), edits=((r"--out DIR\b", "--out out/cal --twin 0"),
                                        (r"\bSUBJECT\b", "SYN01")),
          instead=(Instead("--scheduler tcp://host:8786",
                           "needs a running Dask cluster; tests/clinical/test_dask.py runs the "
                           "subjects on a local one", check_scheduler_option),),
          check=calibrated("out/cal/physiological.csv", "out/cal/report.md",
                           "out/cal/ssp/SYN01.ssp")),
    Entry("README.md", ".venv/bin/cosim run SCENARIO.yaml --out DIR    # any scenario",
          prepare=tiny_scenario(),
          edits=((r"\bDIR\b", "out/use"), (r"\bA\.yaml", RCR_LIVER[0]),
                 (r"\bB\.yaml", RCR_LIVER[1])),
          instead=(Instead("cosim build-fmus", "rebuilds the checkout's fmus/ for three "
                           "platforms (minutes, cross compilers); tests/lumped/ builds FMUs",
                           check_build_fmus),
                   Instead("cosim benchmark", "speed figures are never measured in tests "
                           "(benchmarks/, `make bench`)", check_benchmark)),
          check=files_of_use),
    Entry("README.md", 'run_scenario("scenarios/single_artery_cca.yaml"',
          check=printed("ok 0 7 periodic state after")),
    Entry("README.md", "PeriodicTable.from_file(resources.scenarios()", how="elsewhere",
          check=printed("periodic state after")),
    Entry("docs/clinical.md", "calibrate data/cohort/physiological_cohort.csv --out out/calibration",
          edits=((r"--out out/calibration", "--out out/calibration --subjects PHY04"),),
          check=calibrated("out/calibration/physiological.csv", "out/calibration/twin.csv",
                           "out/calibration/report.md")),
    Entry("docs/clinical.md", "synthetic --n 60 --seed 7 --out out/twin",
          edits=((r"--n 60", "--n 1"),),
          check=calibrated("out/twin/physiological_cohort_truth.csv",
                           "out/twin/calibration/twin.csv", "out/twin/calibration/report.md")),
    Entry("docs/clinical.md", "calibrate data/cohort/synthetic_cohort.csv --out out/paper --chain paper",
          edits=((r"--out out/paper", "--out out/paper --subjects SYN01 --twin 0"),),
          check=calibrated("out/paper/parameters.csv", "out/paper/validation.csv")),
    Entry("docs/clinical.md", "--n 33 --model-error --out data/cohort",
          edits=((r"--n 33", "--n 1"),),
          check=model_error_cohort_of_one),
    Entry("data/cohort/README.md", "synthetic --n 33 --out data/cohort",
          edits=((r"--n 33", "--n 1"),), check=same_first_subject("physiological_cohort.csv")),
    Entry("data/cohort/README.md", "synthetic --n 33 --model-error --out data/cohort",
          edits=((r"--n 33", "--n 1"),), check=same_first_subject("model_error_cohort.csv")),
    Entry("data/cohort/README.md", "cosim.clinical.synthetic data/cohort/synthetic_cohort.csv",
          check=same_file("data/cohort/synthetic_cohort.csv")),
    Entry("docs/architecture.md", "IMPEDANCE = EndKind("),   # also run, and checked, by
    #                                 tests/architecture/test_new_end_kind.py
    Entry("docs/components.md", "outlet = Port(liver, flow=\"Q_a\", pressure=\"P_a\")"),
    Entry("docs/organ-models.md", "simulate_fmu(\"fmus/fmi3/Cosim_Organs_Liver.fmu\""),
    Entry("docs/organ-models.md", "with FMUInstance(\"fmus/fmi2/Cosim_Organs_Liver.fmu\""),
    Entry("docs/organ-models.md", "EcosSimulationStructure()"),
    Entry("docs/organ-models.md", "r = cl.resect(loop, (0.0, 0.225, 0.15), habr_gain=1.8)",
          edits=((r"periodic_state\(r, 250,", "periodic_state(r, 20,"),)),
    Entry("scenarios/hepatectomy/README.md", "--show hepatic_artery@x4:Q hepatic_artery@x4:P",
          check=hepatectomy_table),
    Entry("scenarios/boileau2015/README.md", "cosim run scenarios/boileau2015/ibif.yaml",
          check=periodic_ibif),
    Entry("docs/solver.md", "-X importtime -m cosim.cli run", check=import_times),
    # the intact loop and the 90 % resection, 3 cycles each (the seven to their periodic
    # state take minutes: tests/solve/coupling/test_hepatectomy_closed_loop.py runs three)
    Entry("docs/hepatectomy.md", "--versus \"resection [%]=0,30,50,70,75,80,90\"",
          edits=((r"    scenarios/hepatectomy/closed_loop_resected_(30|50|70|75|80)\.yaml \\\n",
                  ""), (r"=0,30,50,70,75,80,90", "=0,90")),
          prepare=short_closed_loops("closed_loop/closed_loop.yaml",
                                     "hepatectomy/closed_loop_resected_90.yaml"),
          check=hepatectomy_closed_loop),
)


def entry_of(block: Block) -> list[Entry]:
    return [e for e in ENTRIES if e.file == block.file and e.phrase in block.text]


# -- the tests -----------------------------------------------------------------------------
def test_every_block_has_one_entry_and_every_entry_one_block():
    missing = [b.id for b in RUN if not entry_of(b)]
    assert not missing, ("documented blocks without an entry in ENTRIES (a runner, overrides, "
                         f"or a reason they cannot run here): {missing}")
    doubled = [b.id for b in RUN if len(entry_of(b)) > 1]
    assert not doubled, f"blocks matched by more than one entry: {doubled}"
    stale = [f"{e.file}: {e.phrase!r}" for e in ENTRIES
             if not any(e.file == b.file and e.phrase in b.text for b in RUN)]
    assert not stale, f"entries whose block is gone: {stale}"


def test_no_unlabelled_command_blocks():
    bare = [b.id for b in BLOCKS if b.lang == ""
            and any(COMMAND_LINE.match(ln) for ln in b.text.splitlines())]
    assert not bare, f"blocks holding commands without a shell label (```sh): {bare}"


SYNOPSES = [b for b in BLOCKS if b.lang == "text" and b.text.startswith("cosim ")]


@pytest.mark.parametrize("block", SYNOPSES, ids=lambda b: b.id)
def test_a_synopsis_names_only_options_the_command_has(block):
    """A ``text`` block that starts ``cosim <command>`` is a synopsis, not a command: each of
    its options must be one that ``cosim <command> --help`` lists."""
    command = block.text.split()[1]
    options = set(re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", block.text))
    assert options
    help_lists(command, *sorted(options))


def test_an_unknown_block_would_fail(tmp_path):
    """The rule above bites: a new block nobody listed has no entry."""
    new = Block("README.md", 1, "sh", ".venv/bin/cosim run NEW.yaml --out DIR\n")
    assert entry_of(new) == []


def _script(block: Block, e: Entry) -> str:
    text = block.text
    if block.lang == "console":
        text = "\n".join(ln[2:] for ln in text.splitlines() if ln.startswith("$ ")) + "\n"
    for old, new in e.edits:
        changed = re.sub(old, new, text)
        assert changed != text, f"{block.id}: the override {old!r} matches nothing"
        text = changed
    # remove the lines that cannot run here (with their continuation lines)
    kept, lines, k = [], text.splitlines(), 0
    while k < len(lines):
        stmt = [lines[k]]
        while stmt[-1].rstrip().endswith("\\") and k + 1 < len(lines):
            k += 1
            stmt.append(lines[k])
        if not any(i.phrase in "\n".join(stmt) for i in e.instead):
            kept.extend(stmt)
        k += 1
    return "\n".join(kept) + "\n"


@pytest.mark.parametrize("block", RUN, ids=lambda b: b.id)
def test_documented_block(block, tmp_path):
    entries = entry_of(block)
    if len(entries) != 1:
        pytest.fail(f"{block.id}: no entry (or several) in ENTRIES for this block:\n"
                    f"{block.text}")
    e = entries[0]
    work = workspace(tmp_path)
    if e.how == "not_here":
        assert e.reason and e.check, f"{block.id}: a block that cannot run needs a reason " \
                                     "and a check"
        e.check(work)
        return
    for i in e.instead:
        assert i.phrase in block.text, f"{block.id}: no line with {i.phrase!r}"
        assert i.reason
        i.check(work)
    if e.prepare:
        e.prepare(work)
    if block.lang in PYTHON:
        if e.how == "elsewhere":
            where = tmp_path / "anywhere"
            (where / "cosim").mkdir(parents=True)       # must not shadow the package (-P)
            (where / "example.py").write_text(_script(block, e))
            cmd = [sys.executable, "-P", "example.py"]
        else:
            where = work
            (work / "block.py").write_text(_script(block, e))
            cmd = [sys.executable, "block.py"]
    else:
        where = work
        cmd = ["bash", "-c", "set -euo pipefail\n" + _script(block, e)]
    out = subprocess.run(cmd, cwd=where, env=_env(), capture_output=True, text=True,
                         timeout=900)
    assert out.returncode == 0, (f"{block.id} exited {out.returncode}:\n{out.stdout[-3000:]}\n"
                                 f"{out.stderr[-3000:]}")
    assert "Traceback" not in out.stderr, out.stderr[-3000:]
    if e.check:
        e.check(work, out)
