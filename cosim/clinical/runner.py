"""The cohort run: subjects in parallel (local processes or a Dask cluster), resumable.

``DIR/`` layout (everything here is written by cosim; nothing else is touched; the only file
ever removed is a subject's ``.failed.json`` once that subject succeeds):

    DIR/.cosim-calibrate.json    marker: this folder belongs to a calibration run
    DIR/subjects/<id>.json       one finished subject (its inputs' hash, the settings' digest)
    DIR/subjects/<id>.failed.json  a subject that failed, with the message (retried on rerun)
    DIR/parameters.csv, validation.csv, twin.csv, report.md, figures/*.png

Every file is written to a temporary name in the same folder and renamed into place
(``os.replace``, atomic on POSIX), so an interruption never leaves a half-written file. A rerun
recomputes a subject only when it has no result file, when its row of the cohort file or the
settings changed since, or when it failed before. Results travel back to this process, which
alone writes files: workers (processes or Dask) need no shared folder.

Local workers (:class:`LocalPool`) each run one subject at a time: a worker that dies fails its
own subject only and is replaced; workers end with the main process, however it ends
(SIGKILL included: ``prctl(PR_SET_PDEATHSIG)`` on Linux, and a watchdog on the parent).
SIGINT or SIGTERM stops the run between two results: every subject finished by then (also
one a worker had finished but not yet sent) is written, the workers are ended, and
:class:`CohortInterrupted` says so (exit 130 / 143).

A folder that exists, is not empty and has no marker is refused (it holds someone else's files).
"""
from __future__ import annotations

import contextlib
import ctypes
import hashlib
import json
import math
import multiprocessing
import multiprocessing.connection as mp_connection
import os
import signal
import sys
import tempfile
import threading
import time
import traceback
import types
from dataclasses import dataclass, field
from pathlib import Path

from cosim.core.errors import CosimError, InputError
from cosim.io.output_folder import safe_name

from .config import Config

MARKER = ".cosim-calibrate.json"


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _json_default(o):
    import numpy as np
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(type(o).__name__)


def dumps(obj, indent: int | None = None) -> str:
    """JSON with NaN/inf written as null (strict JSON)."""
    def clean(x):
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {str(k): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        return x
    return json.dumps(clean(json.loads(json.dumps(obj, default=_json_default))), indent=indent)


def subject_hash(subject) -> str:
    payload = json.dumps({"id": subject.id, "sex": subject.sex, "values": subject.values},
                         sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def prepare_output(out: Path, cohort_source: str) -> None:
    """Create ``out`` or check that it is ours (see the module docstring)."""
    if out.exists() and not out.is_dir():
        raise InputError("the output folder is a file", source=str(out), key="--out",
                         allowed="a folder (created if missing)")
    marker = out / MARKER
    if out.is_dir() and any(out.iterdir()) and not marker.is_file():
        names = sorted(p.name for p in out.iterdir())[:3]
        raise InputError("the output folder holds files that cosim did not write "
                         f"({', '.join(names)}{', ...' if len(names) == 3 else ''}); nothing "
                         "was changed", source=str(out), key="--out",
                         allowed="an empty or new folder, or the folder of an earlier "
                                 "`cosim calibrate` run (to resume it)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not marker.is_file():
            atomic_write(marker, dumps({"written_by": "cosim calibrate",
                                        "cohort": str(cohort_source)}))
        (out / "subjects").mkdir(exist_ok=True)
    except OSError as err:
        raise InputError(f"cannot write to the output folder: {err.strerror or err}",
                         source=str(out), key="--out", allowed="a writable folder") from None


def result_path(out: Path, sid: str, failed: bool = False) -> Path:
    """``subjects/<id>.json`` (or ``.failed.json``), the id as a file name
    (:func:`~cosim.io.output_folder.safe_name`; the cohort file refuses ids that coincide)."""
    return out / "subjects" / (safe_name(sid) + (".failed.json" if failed else ".json"))


def load_result(out: Path, subject, digest: str) -> dict | None:
    """The stored result of a subject if it is complete and current, else None."""
    p = result_path(out, subject.id)
    if not p.is_file():
        return None
    try:
        d = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    if d.get("input_hash") != subject_hash(subject) or d.get("config_digest") != digest:
        return None
    return d


# -- work items (module-level functions: picklable for processes and Dask) ------------------
def run_subject_task(subject, cfg: Config, chain: str = "paper") -> dict:
    """Calibrate one subject with ``chain`` (``paper``: :mod:`.subject_run`; ``physiological``:
    :mod:`.physiological.chain`); never raises (a failure is returned as a record)."""
    # lazy: the kernels and fmpy load in the worker that runs the task, never in the parent
    # before it forks its workers
    if chain == "physiological":
        from .physiological.chain import calibrate_subject  # lazy: as above
    else:
        from .subject_run import calibrate_subject  # lazy: as above
    t0 = time.perf_counter()
    try:
        rec = calibrate_subject(subject, cfg)
    except CosimError as err:
        rec = {"subject": subject.id, "status": "failed", "error": str(err)}
    except Exception as err:   # a bug must not stop the cohort; keep the traceback
        rec = {"subject": subject.id, "status": "failed",
               "error": f"internal error: {type(err).__name__}: {err}",
               "traceback": traceback.format_exc()}
    rec["wall_s"] = time.perf_counter() - t0
    rec["pid"] = os.getpid()
    return rec


def run_twin_task(case: dict, cfg: Config) -> dict:
    from .twin import run_twin_case   # lazy: in the worker, as in run_subject_task
    try:
        return run_twin_case(case, cfg)
    except CosimError as err:
        return {"case": case["name"], "status": "failed", "error": str(err)}


@dataclass
class CohortRun:
    records: dict = field(default_factory=dict)      # subject id -> record
    twin: list = field(default_factory=list)
    computed: int = 0
    reused: int = 0
    wall: float = 0.0
    workers: int = 0
    engine: str = "processes"


class CohortInterrupted(CosimError):
    """SIGINT or SIGTERM stopped a cohort run; every subject finished until then is kept."""

    def __init__(self, signum: int, kept: int):
        self.signum, self.kept = signum, kept
        super().__init__(f"interrupted by {signal.Signals(signum).name}")

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


# -- local worker processes -----------------------------------------------------------------
PR_SET_PDEATHSIG = 1
WATCHDOG_S = 1.0
"""[s] How often a worker checks that the process that started it is still there."""


def _die_with_parent(parent: int) -> None:
    """In a worker: end when the main process ends, however it ends (SIGKILL included). On
    Linux the kernel sends SIGKILL (``prctl(PR_SET_PDEATHSIG)``); everywhere a watchdog thread
    ends the worker within WATCHDOG_S once its parent is gone (it is then re-parented)."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:     # the parent went before the prctl took effect
        os._exit(1)

    def watch():
        while True:
            time.sleep(WATCHDOG_S)
            if os.getppid() != parent:
                os._exit(1)
    threading.Thread(target=watch, name="cosim-parent-watchdog", daemon=True).start()


def _worker_main(conn, parent: int) -> None:
    """A worker: run the (function, arguments) it is sent, one at a time, and send back
    ("ok", result) or ("error", message, traceback); ``None`` ends it. The main process alone
    decides on signals: SIGINT (a Ctrl-C reaches the whole process group) is ignored here."""
    _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            break
        if msg is None:
            break
        fn, args = msg
        try:
            reply = ("ok", fn(*args))
        except BaseException as err:       # noqa: BLE001 - reported to the main process
            reply = ("error", f"{type(err).__name__}: {err}", traceback.format_exc())
        try:
            conn.send(reply)
        except (OSError, ValueError):
            break
    conn.close()


class _Worker:
    def __init__(self, ctx):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, os.getpid()), daemon=True,
                                name="cosim-calibrate-worker")
        self.proc.start()
        child.close()
        self.task = None                   # (key, fn, args) being run


class LocalPool:
    """Worker processes that each run one task at a time, sent through a pipe of their own, so
    that the main process knows which task each worker runs: a worker that dies (killed,
    crashed) fails only its own task, and a new worker takes its place; the others go on.
    Workers end with the main process (:func:`_die_with_parent`)."""

    def __init__(self, workers: int):
        self.ctx = multiprocessing.get_context(
            "fork" if sys.platform.startswith("linux") else "spawn")
        self.size = max(1, workers)
        self.workers: list[_Worker] = []
        self.restarts = 0

    def run(self, tasks, stopped=lambda: False):
        """Run ``tasks`` [(key, fn, args)]; yields (key, reply) as they finish, reply
        ("ok", result), ("error", message, traceback) or ("died", message). Returns early
        (after the replies already there) once ``stopped()`` is true."""
        pending = list(tasks)[::-1]
        while len(self.workers) < min(self.size, len(pending)):
            self.workers.append(_Worker(self.ctx))
        while pending or any(w.task for w in self.workers):
            for w in self.workers:
                if w.task is None and pending and not stopped():
                    self._send(w, pending.pop())
            busy = [w for w in self.workers if w.task is not None]
            if not busy:
                return
            ready = mp_connection.wait([w.conn for w in busy] + [w.proc.sentinel for w in busy],
                                       timeout=0.2)
            for w in busy:
                if w.conn in ready or (w.proc.sentinel in ready and w.conn.poll()):
                    try:
                        reply = w.conn.recv()
                    except (EOFError, OSError):
                        reply = None
                    if reply is not None:
                        key, w.task = w.task[0], None
                        yield key, reply
                        continue
                if w.conn in ready or w.proc.sentinel in ready or not w.proc.is_alive():
                    key, w.task = w.task[0], None
                    w.proc.join(timeout=5.0)          # its exit status, for the message
                    yield key, ("died", _death(w.proc))
                    self._replace(w, needed=bool(pending))
            if stopped():
                return

    def finished_now(self):
        """Replies that are already there (read without waiting): a stopped run keeps them."""
        for w in self.workers:
            if w.task is not None and w.conn.poll():
                try:
                    reply = w.conn.recv()
                except (EOFError, OSError):
                    continue
                key, w.task = w.task[0], None
                yield key, reply

    def _send(self, w: _Worker, task):
        w.task = task
        try:
            w.conn.send(task[1:])
        except (OSError, ValueError):     # it died while idle: a new one runs the task
            self._replace(w, needed=True)
            self._send(self.workers[-1], task)

    def _replace(self, w: _Worker, needed: bool):
        w.task = None
        w.conn.close()
        w.proc.join(timeout=1.0)
        self.workers.remove(w)
        if needed:
            self.workers.append(_Worker(self.ctx))
            self.restarts += 1

    def shutdown(self, kill: bool = False):
        """End the workers: asked to (after their task), or at once (``kill``)."""
        for w in self.workers:
            if kill and w.proc.is_alive():
                w.proc.kill()
            else:
                try:
                    w.conn.send(None)
                except (OSError, ValueError):
                    pass
        for w in self.workers:
            w.proc.join(timeout=None if not kill else 5.0)
            if w.proc.is_alive():
                w.proc.kill()
                w.proc.join(timeout=5.0)
            w.conn.close()
        self.workers = []


def _death(proc) -> str:
    code = proc.exitcode
    if code is not None and code < 0:
        try:
            how = f"killed by {signal.Signals(-code).name}"
        except ValueError:
            how = f"killed by signal {-code}"
    else:
        how = f"exit status {code}"
    return f"the worker running it died ({how}); rerun to retry"


def _dask_client(scheduler: str):
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler needs dask.distributed (pip install 'dask[distributed]')",
                         key="--scheduler", value=scheduler) from None
    try:
        client = Client(scheduler, timeout=5, set_as_default=False)
    except (OSError, TimeoutError) as err:
        raise InputError(f"cannot reach the Dask scheduler: {err}", key="--scheduler",
                         value=scheduler, allowed="the address of a running scheduler, e.g. "
                         "tcp://host:8786") from None
    n = len(client.scheduler_info().get("workers", {}))
    if n == 0:
        client.close()
        raise InputError("the Dask scheduler has no workers", key="--scheduler",
                         value=scheduler, allowed="a scheduler with at least one worker")
    return _DaskExecutor(client), n


class _DaskExecutor:
    """The part of the executor interface used here, on a dask.distributed Client."""

    def __init__(self, client):
        self.client = client

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def as_completed(self, futures):
        from distributed import as_completed
        with self.client.as_current():
            yield from as_completed(list(futures))

    def shutdown(self, wait=True, cancel_futures=False):
        self.client.close()


@contextlib.contextmanager
def _signals():
    """SIGINT and SIGTERM noted (the run stops between two results and keeps them); a second
    signal stops at once (KeyboardInterrupt). Outside the main thread: nothing installed."""
    caught = types.SimpleNamespace(signum=None)

    def handle(signum, frame):
        if caught.signum is not None:
            raise KeyboardInterrupt
        caught.signum = signum
    try:
        old = {sig: signal.signal(sig, handle) for sig in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:
        old = {}
    try:
        yield caught
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def _eta(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} h"
    if seconds >= 60:
        return f"{int(seconds // 60)} min {int(seconds % 60):02d} s"
    return f"{seconds:.0f} s"


def run_cohort(cohort, out: Path, cfg: Config, *, workers: int | None = None,
               scheduler: str | None = None, twin_cases: list | None = None,
               progress=None, chain: str = "paper") -> CohortRun:
    """Calibrate the cohort's subjects into ``out`` with ``chain`` (resumable; see the module
    docstring; a stored result of the other chain is not reused).

    Raises :class:`CohortInterrupted` after SIGINT or SIGTERM, once every result that had
    arrived is written."""
    out = Path(out)
    prepare_output(out, cohort.source)
    digest = cfg.digest() if chain == "paper" else f"{cfg.digest()}-{chain}"
    run = CohortRun()
    todo = []
    for s in cohort.subjects:
        rec = load_result(out, s, digest)
        if rec is not None:
            run.records[s.id] = rec
            run.reused += 1
            result_path(out, s.id, failed=True).unlink(missing_ok=True)   # stale failure
        else:
            todo.append(s)
    twin_cases = list(twin_cases or [])
    twin_file = out / "subjects" / "_twin.json"
    if twin_cases and twin_file.is_file():
        try:
            stored = json.loads(twin_file.read_text())
            if stored.get("config_digest") == digest and \
                    stored.get("cases") == [c["name"] for c in twin_cases]:
                run.twin, twin_cases = stored["results"], []
        except (OSError, ValueError):
            pass
    say = progress or (lambda msg: None)
    total = len(todo) + len(twin_cases)
    if run.reused:
        say(f"{run.reused} subject(s) already done in {out}/subjects/, {len(todo)} to compute")
    t0 = time.perf_counter()
    if total == 0:
        run.wall = 0.0
        return run
    workers = workers or os.cpu_count() or 1
    subjects = {s.id: s for s in todo}
    tasks = [(("subject", s.id), run_subject_task, (s, cfg, chain)) for s in todo]
    tasks += [(("twin", c["name"]), run_twin_task, (c, cfg)) for c in twin_cases]
    twin_results: list = []
    count = [0]

    def handle(key, reply):
        kind, name = key
        if reply[0] == "ok":
            rec = reply[1]
        elif reply[0] == "error":
            rec = {"status": "failed", "error": f"internal error: {reply[1]}",
                   "traceback": reply[2]}
        else:
            rec = {"status": "failed", "error": reply[1]}
        count[0] += 1
        done = count[0]
        wall = time.perf_counter() - t0
        head = (f"[{done}/{total} {100 * done / total:.0f} %, ETA "
                f"{_eta(wall / done * (total - done))}]")
        if kind == "twin":
            rec = {"case": name, **rec}
            twin_results.append(rec)
            say(f"{head} twin case {name}: {rec.get('status', 'ok')}")
            return
        rec = {"subject": name, **rec}
        s = subjects[name]
        rec["input_hash"], rec["config_digest"] = subject_hash(s), digest
        rec["synthetic"] = cohort.synthetic
        failed = rec.get("status") == "failed"
        atomic_write(result_path(out, s.id, failed), dumps(rec))
        if not failed:      # a failure file of an earlier run is stale now
            result_path(out, s.id, failed=True).unlink(missing_ok=True)
        run.records[s.id] = rec
        run.computed += 1
        msg = rec.get("error", "").split("\n")[0] if failed else \
            f"{rec.get('simulations', 0)} simulations"
        say(f"{head} {s.id}: {rec['status']} ({rec.get('wall_s', 0):.1f} s) {msg}")

    with _signals() as caught:
        def stopped():
            return caught.signum is not None
        if scheduler is None:
            pool = LocalPool(min(workers, total))
            run.workers, run.engine = pool.size, "processes"
            try:
                for key, reply in pool.run(tasks, stopped):
                    handle(key, reply)
                if stopped():
                    for key, reply in list(pool.finished_now()):
                        handle(key, reply)
            finally:
                pool.shutdown(kill=stopped())
        else:
            ex, run.workers = _dask_client(scheduler)
            run.engine = "dask"
            try:
                futures = {ex.submit(fn, *args): key for key, fn, args in tasks}
                for fut in ex.as_completed(futures):
                    try:
                        reply = ("ok", fut.result())
                    except Exception as err:      # a lost Dask worker
                        reply = ("died", f"the worker running it died ({type(err).__name__}: "
                                 f"{err}); rerun to retry")
                    handle(futures[fut], reply)
                    if stopped():
                        break
            finally:
                try:
                    ex.shutdown(wait=True)
                except Exception:
                    pass
        if stopped():
            raise CohortInterrupted(caught.signum, run.computed + run.reused)
    if twin_results:
        order = [c["name"] for c in twin_cases]
        twin_results.sort(key=lambda r: order.index(r.get("case")))
        run.twin = twin_results
        if all(r.get("status") != "failed" for r in twin_results):
            atomic_write(twin_file, dumps({"config_digest": digest, "cases": order,
                                           "results": twin_results}))
    run.wall = time.perf_counter() - t0
    return run
