"""Shared pieces of the command-line corpus (tests/cli, tests/app, tests/io): a tiny scenario, a
tree fingerprint, a runner."""

import hashlib
import json
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from cosim.cli import main
from tiny_scenario import TINY as TINY_BASE, write_inflow

REPO = Path(__file__).resolve().parents[1]

TINY = {**TINY_BASE, "output": {"plots": False}}   # the plot takes a second; one test draws it


def tiny(**changes) -> dict:
    """A copy of TINY; ``changes`` maps 'section.key' (or 'vessels.key') to a new value."""
    data = json.loads(json.dumps(TINY))
    for path, value in changes.items():
        node = data["vessels"][0] if path.startswith("vessels.") else data
        parts = path.split(".")[1:] if path.startswith("vessels.") else path.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        if value is None:
            node.pop(parts[-1], None)
        else:
            node[parts[-1]] = value
    return data


def write_scenario(folder: Path, data: dict, name: str = "s.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    write_inflow(folder)
    p = folder / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def tree(root: Path, skip: Path | None = None) -> dict:
    """Every entry under ``root`` (except under ``skip``): content hash, mode, link target."""
    out = {}
    skip = Path(os.path.realpath(skip)) if skip is not None else None
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        d = Path(dirpath)
        if skip is not None and Path(os.path.realpath(d)) == skip:
            dirnames[:] = []
            continue
        out[str(d.relative_to(root)) + "/"] = stat.S_IMODE(d.lstat().st_mode)
        for name in dirnames + filenames:
            p = d / name
            rel = str(p.relative_to(root))
            if p.is_symlink():
                out[rel] = ("link", os.readlink(p))
            elif p.is_file():
                out[rel] = (stat.S_IMODE(p.stat().st_mode),
                            hashlib.sha256(p.read_bytes()).hexdigest())
    return out


class Cli:
    """Runs ``cosim`` in this process and keeps the exit code and the terminal output."""

    def __init__(self, capsys):
        self.capsys = capsys

    def __call__(self, *args) -> tuple[int, str]:
        code = main([str(a) for a in args])
        err = self.capsys.readouterr().err
        assert "Traceback" not in err, err
        return code, err


def summary(out: Path) -> dict:
    return json.loads((Path(out) / "summary.json").read_text())


PYTHON = sys.executable


def start_run(sc, out, *extra, tmp=None):
    """``cosim run sc --out out --no-limits *extra`` as a child process (its stderr piped),
    with ``TMPDIR=tmp`` if given."""
    env = dict(os.environ, TMPDIR=str(tmp)) if tmp is not None else None
    return subprocess.Popen([PYTHON, "-m", "cosim.cli", "run", str(sc), "--out", str(out),
                             "--no-limits", *extra], stderr=subprocess.PIPE, text=True,
                            cwd=sc.parent, env=env)


def wait_for(proc, text, timeout):
    """The child's stderr lines up to the first that holds ``text``; fails the test (and
    kills the child) if none does within ``timeout`` seconds."""
    lines = []
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if text in line:
            return lines
    proc.kill()
    pytest.fail(f"no {text!r} from cosim: {''.join(lines)}")

